#include "sim/fake_rig/view.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

namespace hmc::sim {

namespace {

cv::Mat to_cv(const Eigen::Matrix3d& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

}  // namespace

Eigen::Matrix3d view_map(const model::StereoCalibration& recorded, int camera, double pan0_rad,
                         double tilt0_rad, double pan_rad, double tilt_rad,
                         const Eigen::Vector3d& person_W) {
  const model::PtuMount mount = recorded.ptu ? *recorded.ptu : model::PtuMount{};
  const Eigen::Isometry3d T_left_cam =
      camera == 1 ? recorded.T_left_right() : Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d T_W_then = mount.T_W_cam(pan0_rad, tilt0_rad) * T_left_cam;
  const Eigen::Isometry3d T_W_now = mount.T_W_cam(pan_rad, tilt_rad) * T_left_cam;
  // x_now = R x_then + t.
  const Eigen::Isometry3d T_now_then = T_W_now.inverse() * T_W_then;
  Eigen::Matrix3d M = T_now_then.linear();
  if (person_W.allFinite()) {
    const double depth = (T_W_then.inverse() * person_W).z();
    if (depth > 0.1) M += T_now_then.translation() * Eigen::RowVector3d(0.0, 0.0, 1.0 / depth);
  }
  return M;
}

TurnedView::TurnedView(const model::CameraCalibration& then, const model::CameraCalibration& now)
    : K_then_(then.K), D_then_(then.D), size_(now.width, now.height) {
  std::vector<cv::Point2f> pixels;
  pixels.reserve(static_cast<std::size_t>(size_.area()));
  for (int v = 0; v < size_.height; ++v) {
    for (int u = 0; u < size_.width; ++u) pixels.emplace_back(u, v);
  }
  cv::undistortPoints(pixels, rays_now_, to_cv(now.K), now.D);
  // Distortion polynomials fold far rays back into the image; rays well outside the recorded
  // corners are sent nowhere instead.
  std::vector<cv::Point2f> corners{
      {0.0f, 0.0f},
      {static_cast<float>(then.width), 0.0f},
      {0.0f, static_cast<float>(then.height)},
      {static_cast<float>(then.width), static_cast<float>(then.height)}};
  std::vector<cv::Point2f> corner_rays;
  cv::undistortPoints(corners, corner_rays, to_cv(then.K), then.D);
  for (const cv::Point2f& r : corner_rays)
    max_ray_sq_ = std::max(max_ray_sq_, 1.2 * 1.2 * r.dot(r));
  rays_then_.resize(rays_now_.size());
  pixels_then_.resize(rays_now_.size());
  map_x_.create(size_, CV_32FC1);
  map_y_.create(size_, CV_32FC1);
}

void TurnedView::render(const cv::Mat& recorded, const Eigen::Matrix3d& M_now_then, cv::Mat& out) {
  const Eigen::Matrix3d M_then_now = M_now_then.inverse();
  for (std::size_t i = 0; i < rays_now_.size(); ++i) {
    const Eigen::Vector3d r = M_then_now * Eigen::Vector3d(rays_now_[i].x, rays_now_[i].y, 1.0);
    // A ray from behind or far outside the recorded camera maps nowhere (outside the image).
    const bool seen =
        r.z() > 1e-6 && (r.x() * r.x() + r.y() * r.y()) / (r.z() * r.z()) < max_ray_sq_;
    rays_then_[i] = seen ? cv::Point3f(static_cast<float>(r.x() / r.z()),
                                       static_cast<float>(r.y() / r.z()), 1.0f)
                         : cv::Point3f(0.0f, 0.0f, 1.0f);
    if (!seen) rays_then_[i].z = -1.0f;  // marked; overwritten below
  }
  cv::projectPoints(rays_then_, no_motion_, no_motion_, to_cv(K_then_), D_then_, pixels_then_);
  for (std::size_t i = 0; i < rays_then_.size(); ++i) {
    if (rays_then_[i].z < 0.0f) pixels_then_[i] = cv::Point2f(-1e4f, -1e4f);
  }
  for (int v = 0; v < size_.height; ++v) {
    auto* mx = map_x_.ptr<float>(v);
    auto* my = map_y_.ptr<float>(v);
    for (int u = 0; u < size_.width; ++u) {
      const cv::Point2f& p = pixels_then_[static_cast<std::size_t>(v) * size_.width + u];
      mx[u] = p.x;
      my[u] = p.y;
    }
  }
  cv::remap(recorded, out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
}

}  // namespace hmc::sim
