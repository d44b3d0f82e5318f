#include "test_scene.h"

#include <algorithm>
#include <array>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace hmc::cues::testing {

Scene::Scene(cv::Size processing_size) : calib(model::default_stereo_calibration()) {
  rig = std::make_unique<model::StereoRig>(calib, processing_size);
  body = std::make_unique<model::BodyModel>();
  projector = std::make_unique<model::Projector>(*body, *rig);
  model::ProjectorConfig render_config;
  render_config.hidden_part_removal = false;
  render_config.project_right = true;  // it paints both images
  render_config.contour_spacing_m = 0.01;
  renderer = std::make_unique<model::Projector>(*body, *rig, render_config);
  T_W_C = rig->T_W_C(0.0, 0.0);
}

model::State Scene::test_state() const {
  model::State x = body->neutral_state(2.2);
  x[model::kShoulderLAbd] = 0.6;
  x[model::kShoulderRAbd] = 0.5;
  x[model::kShoulderLFlex] = 0.3;
  x[model::kShoulderRFlex] = 0.5;
  x[model::kElbowL] = 0.9;
  x[model::kElbowR] = 0.7;
  return x;
}

void Scene::project(const model::State& x, model::PartMask mask, model::ModelView& view) const {
  projector->project(body->pose(x), T_W_C, mask, view);
}

void paint_background(cv::Mat& bgr, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> grey(90, 140);
  std::uniform_int_distribution<int> xs(0, bgr.cols - 1), ys(0, bgr.rows - 1), rs(10, 40);
  bgr.setTo(cv::Scalar(115, 115, 115));
  for (int i = 0; i < 25; ++i) {
    const int g = grey(rng);
    cv::circle(bgr, {xs(rng), ys(rng)}, rs(rng), cv::Scalar(g, g, g), cv::FILLED);
  }
  cv::GaussianBlur(bgr, bgr, cv::Size(0, 0), 6.0);
}

void Scene::render(const model::State& x, PreprocessedFrame& out, uint32_t seed) const {
  out.allocate(rig->processing_size());
  out.T_W_C = T_W_C;
  model::ModelView view;
  renderer->project(body->pose(x), T_W_C, model::PartMask::kFullBody, view);
  const std::array<cv::Scalar, model::kSegmentCount> colour{kShirtBgr,   kSkinBgr, kUpperArmBgr,
                                                            kForearmBgr, kSkinBgr, kUpperArmBgr,
                                                            kForearmBgr, kSkinBgr};
  for (int k = 0; k < 2; ++k) {
    cv::Mat& img = k == 0 ? out.left : out.right;
    paint_background(img, seed);
    const model::CameraView& cam = view.cameras[k];
    std::array<int, model::kSegmentCount> order{};
    for (int s = 0; s < model::kSegmentCount; ++s) order[s] = s;
    std::sort(order.begin(), order.end(),
              [&](int a, int b) { return cam.segments[a].depth_m > cam.segments[b].depth_m; });
    for (const int s : order) {
      std::vector<cv::Point2f> pts;
      for (int i = 0; i < cam.contour_count; ++i) {
        if (cam.contour_segment[i] == s) pts.emplace_back(cam.contour[i].x(), cam.contour[i].y());
      }
      if (pts.size() < 3) continue;
      std::vector<cv::Point2f> hull;
      cv::convexHull(pts, hull);
      std::vector<cv::Point> poly;
      for (const auto& p : hull) poly.emplace_back(cvRound(p.x), cvRound(p.y));
      cv::fillConvexPoly(img, poly, colour[s], cv::LINE_AA);
    }
    cv::cvtColor(img, k == 0 ? out.grey_left : out.grey_right, cv::COLOR_BGR2GRAY);
  }
}

Perturbation perturb(const model::State& x, const model::JointLimits& limits, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  Perturbation p{x, -1};
  if (u(rng) < 0.3) {
    Eigen::Vector3d d(n(rng), n(rng), n(rng));
    d = d.normalized() * (0.10 + 0.10 * u(rng));
    for (int i = 0; i < 3; ++i) p.x[i] += d[i];
    return p;
  }
  p.component =
      model::kTorsoYaw + static_cast<int>(u(rng) * (model::kStateDim - 3)) % (model::kStateDim - 3);
  const double magnitude = 0.3 + 0.2 * u(rng);
  const double sign = u(rng) < 0.5 ? -1.0 : 1.0;
  const int i = p.component;
  p.x[i] = x[i] + sign * magnitude;
  if (p.x[i] < limits.min[i] || p.x[i] > limits.max[i]) p.x[i] = x[i] - sign * magnitude;
  return p;
}

}  // namespace hmc::cues::testing
