// Cue 3d's body-depth term: the block-matching disparity map of the stage, the truncated depth
// error of the model's segment axes, and its place in the combined likelihood; palms behind
// the scene (scene_occlusion), which the same map shows.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>
#include <utility>
#include <vector>

#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/combined/cue_likelihood.h"
#include "cues/skin/skin_model.h"
#include "test_scene.h"

namespace hmc::cues {
namespace {

SkinModel shipped_skin() {
  return SkinModel::load(std::filesystem::path(HMC_SOURCE_DIR) / "config/skin/default.yaml");
}

// A fronto-parallel textured plane seen by the rectified pair: the right image is the left one
// moved `disparity_px` to the left.
void textured_plane(cv::Size size, int disparity_px, PreprocessedFrame& f) {
  f.allocate(size);
  cv::Mat wide(size.height, size.width + disparity_px, CV_8UC3);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> grey(30, 220);
  for (int y = 0; y < wide.rows; y += 2) {
    for (int x = 0; x < wide.cols; x += 2) {
      const int g = grey(rng);
      cv::rectangle(wide, cv::Rect(x, y, 2, 2), cv::Scalar(g, g, g), cv::FILLED);
    }
  }
  wide(cv::Rect(0, 0, size.width, size.height)).copyTo(f.left);
  wide(cv::Rect(disparity_px, 0, size.width, size.height)).copyTo(f.right);
  cv::cvtColor(f.left, f.grey_left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(f.right, f.grey_right, cv::COLOR_BGR2GRAY);
}

TEST(BodyDepth, StageMeasuresTheDisparityOfATexturedPlane) {
  const testing::Scene scene;
  const SkinModel skin = shipped_skin();
  Blobs3DPrepare prepare(skin, *scene.rig);
  PreprocessedFrame f;
  textured_plane(scene.rig->processing_size(), 10, f);
  f.T_W_C = scene.T_W_C;
  Blobs3DMeasurement m;
  prepare.process(f, m);
  ASSERT_TRUE(m.valid);
  ASSERT_EQ(m.disparity.type(), CV_16S);
  ASSERT_EQ(m.disparity.size(), f.left.size());
  EXPECT_DOUBLE_EQ(m.fx_baseline, scene.rig->fx() * scene.rig->baseline_m());
  // Away from the left border the matcher cannot search (num disparities + half a block).
  int valid = 0, right = 0, total = 0;
  for (int y = 10; y < m.disparity.rows - 10; ++y) {
    for (int x = 70; x < m.disparity.cols - 10; ++x) {
      const int16_t d = m.disparity.at<int16_t>(y, x);
      ++total;
      if (d <= 0) continue;
      ++valid;
      if (std::abs(d - 160) <= 4) ++right;  // 10 px within a quarter pixel
    }
  }
  EXPECT_GT(valid, total * 9 / 10);
  EXPECT_GT(right, valid * 95 / 100);

  Blobs3DConfig off;
  off.body_depth = false;
  Blobs3DPrepare without(skin, *scene.rig, off);
  without.process(f, m);
  EXPECT_TRUE(m.disparity.empty());
}

// A measurement whose every pixel has the disparity of depth `depth_m`.
Blobs3DMeasurement flat_disparity(const model::StereoRig& rig, double depth_m) {
  Blobs3DMeasurement m;
  m.fx_baseline = rig.fx() * rig.baseline_m();
  const double d = m.fx_baseline / depth_m;
  m.disparity.create(rig.processing_size(), CV_16S);
  m.disparity.setTo(cv::Scalar(std::lround(16.0 * d)));
  m.valid = true;
  return m;
}

TEST(BodyDepth, ScoreIsTheTruncatedDepthErrorOfTheFrontSurface) {
  const testing::Scene scene;
  const model::StereoRig& rig = *scene.rig;
  Blobs3DMeasurement m = flat_disparity(rig, 2.0);
  const double measured = m.fx_baseline / (std::lround(16.0 * m.fx_baseline / 2.0) / 16.0);
  const auto one_axis = [&](double axis_depth) {
    SegmentAxes axes;
    axes[0].a_C = Eigen::Vector3d(-0.1, -0.2, axis_depth);
    axes[0].b_C = Eigen::Vector3d(0.1, 0.2, axis_depth);
    axes[0].r_a = axes[0].r_b = 0.05;
    // Off-axis samples a semi-axis nearer than the axis too, 2.5 cm to either side.
    axes[0].x_a = axes[0].x_b = 0.05;
    axes[0].side_C = Eigen::Vector3d(0.5, 0.0, 0.0);
    axes[0].front_C = Eigen::Vector3d(0.0, 0.0, -1.0);
    axes[0].active = true;
    return axes;
  };
  // The surface facing the camera is one radius nearer than the axis.
  EXPECT_NEAR(*body_depth_score(one_axis(measured + 0.05), rig, m, 0.3), 0.0, 1e-5);
  EXPECT_NEAR(*body_depth_score(one_axis(measured + 0.15), rig, m, 0.3), 0.1, 1e-5);
  EXPECT_NEAR(*body_depth_score(one_axis(measured - 0.05), rig, m, 0.3), 0.1, 1e-5);
  EXPECT_NEAR(*body_depth_score(one_axis(measured + 2.0), rig, m, 0.3), 0.3, 1e-6);

  // Pixels without a match are skipped; with none the term is absent, as without a map or
  // with the segment outside the image.
  m.disparity.setTo(cv::Scalar(-16));
  EXPECT_FALSE(body_depth_score(one_axis(2.0), rig, m, 0.3).has_value());
  m.disparity.release();
  EXPECT_FALSE(body_depth_score(one_axis(2.0), rig, m, 0.3).has_value());
  m = flat_disparity(rig, 2.0);
  SegmentAxes outside = one_axis(2.0);
  outside[0].a_C.x() = outside[0].b_C.x() = 5.0;
  EXPECT_FALSE(body_depth_score(outside, rig, m, 0.3).has_value());
}

// A disparity map of the model itself at `truth`: every segment painted far to near as discs at
// the surface points the score samples, at their depths.
Blobs3DMeasurement model_disparity(const testing::Scene& scene, const model::State& truth) {
  Blobs3DMeasurement m = flat_disparity(*scene.rig, 6.0);
  SegmentAxes axes;
  segment_axes(*scene.body, scene.body->pose(truth), scene.T_W_C.inverse(),
               model::PartMask::kFullBody, axes);
  std::vector<int> order(model::kSegmentCount);
  for (int s = 0; s < model::kSegmentCount; ++s) order[s] = s;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return axes[a].a_C.z() + axes[a].b_C.z() > axes[b].a_C.z() + axes[b].b_C.z();
  });
  for (const int s : order) {
    const SegmentAxis& axis = axes[s];
    constexpr int kSteps = 20;
    for (int k = 0; k < kSteps; ++k) {
      const double t = (k + 0.5) / kSteps;
      const Eigen::Vector3d p = axis.a_C + t * (axis.b_C - axis.a_C);
      const double r = axis.r_a + t * (axis.r_b - axis.r_a);
      const double x_semi = axis.x_a + t * (axis.x_b - axis.x_a);
      // The surface the score samples: a radius in front of the axis, and the off-axis points.
      const std::array<std::pair<Eigen::Vector3d, double>, 3> surface{
          {{p, p.z() - r},
           {p + x_semi * (axis.front_C + axis.side_C), 0.0},
           {p + x_semi * (axis.front_C - axis.side_C), 0.0}}};
      for (const auto& [q, given_depth] : surface) {
        const double depth = given_depth > 0.0 ? given_depth : q.z();
        const Eigen::Vector2d px = scene.rig->project_left(q);
        cv::circle(m.disparity, cv::Point(cvRound(px.x()), cvRound(px.y())),
                   std::max(1, cvRound(0.3 * scene.rig->fx() * x_semi / q.z())),
                   cv::Scalar(std::lround(16.0 * m.fx_baseline / depth)), cv::FILLED);
      }
    }
  }
  return m;
}

TEST(BodyDepth, LikelihoodSeesATurnedTorsoThatTheSkinBlobsCannot) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  const Blobs3DMeasurement m = model_disparity(scene, truth);
  CuesConfig config;
  config.cues = {"3d"};
  const CueLikelihood likelihood(*scene.body, *scene.projector, config);
  FrameMeasurements frame;
  frame.blobs3d = &m;  // no skin blobs: only the body-depth term can speak
  frame.T_W_C = scene.T_W_C;
  CueLikelihood with = likelihood;
  with.set_frame(frame);
  CueTerms at_truth, turned_terms;
  const double ll_truth = with.evaluate(truth, model::PartMask::kFullBody, &at_truth);
  model::State turned = truth;
  turned[model::kTorsoYaw] += 0.8;
  const double ll_turned = with.evaluate(turned, model::PartMask::kFullBody, &turned_terms);
  ASSERT_TRUE(at_truth.body_depth_present);
  // Not 0: where segments meet, the nearer one's paint covers the other's axis.
  EXPECT_LT(at_truth.body_depth_m, 0.02);
  EXPECT_GT(turned_terms.body_depth_m, 0.04);
  EXPECT_GT(ll_truth, ll_turned + 0.05);
  EXPECT_FALSE(at_truth.present[static_cast<int>(Cue::kBlobs3D)]) << "no skin blob was given";

  // While searching (not locked) the term is scored all the same: it needs no skin colour.
  frame.mode = ScoringMode::kSearch;
  with.set_frame(frame);
  CueTerms searching;
  EXPECT_EQ(with.evaluate(turned, model::PartMask::kFullBody, &searching), ll_turned);
  EXPECT_TRUE(searching.body_depth_present);
  EXPECT_EQ(searching.body_depth_m, turned_terms.body_depth_m);
}

TEST(BodyDepth, BehindSceneNeedsASurfaceNearerThanThePalmAndThePersonsFront) {
  const testing::Scene scene;
  const model::StereoRig& rig = *scene.rig;
  Blobs3DMeasurement m = flat_disparity(rig, 2.0);
  const Eigen::Vector3d palm(0.1, 0.1, 2.6);
  // A table 0.6 m in front of the palm and 0.5 m in front of the person's front.
  EXPECT_TRUE(behind_scene(palm, 2.5, rig, m, 0.2));
  // The surface is within the margin of the person's front: it may be the person.
  EXPECT_FALSE(behind_scene(palm, 2.1, rig, m, 0.2));
  // A palm in front of the surface, or within the margin behind it, is not hidden by it.
  EXPECT_FALSE(behind_scene(Eigen::Vector3d(0.1, 0.1, 1.9), 2.5, rig, m, 0.2));
  EXPECT_FALSE(behind_scene(Eigen::Vector3d(0.1, 0.1, 2.15), 2.5, rig, m, 0.2));

  // Four matched pixels out of the 25 around the palm are too few to show an occluder; five
  // are enough, and the nearer ones must be at least 60 % of the matched.
  const Eigen::Vector2d px = rig.project_left(palm);
  const int u0 = cvRound(px.x()), v0 = cvRound(px.y());
  const int16_t table = m.disparity.at<int16_t>(v0, u0);
  const int16_t far = static_cast<int16_t>(std::lround(16.0 * m.fx_baseline / 3.5));
  const auto set_grid = [&](int matched, int nearer) {
    m.disparity.setTo(cv::Scalar(-16));
    int k = 0;
    for (int dv = -4; dv <= 4; dv += 2) {
      for (int du = -4; du <= 4; du += 2, ++k) {
        if (k < matched) m.disparity.at<int16_t>(v0 + dv, u0 + du) = k < nearer ? table : far;
      }
    }
  };
  set_grid(4, 4);
  EXPECT_FALSE(behind_scene(palm, 2.5, rig, m, 0.2));
  set_grid(5, 5);
  EXPECT_TRUE(behind_scene(palm, 2.5, rig, m, 0.2));
  set_grid(10, 6);
  EXPECT_TRUE(behind_scene(palm, 2.5, rig, m, 0.2));
  set_grid(10, 5);
  EXPECT_FALSE(behind_scene(palm, 2.5, rig, m, 0.2));
  m.disparity.release();
  EXPECT_FALSE(behind_scene(palm, 2.5, rig, m, 0.2));
}

TEST(BodyDepth, MeasuredDepthAlongASegmentIsTheMedianOfItsMatchedPixels) {
  const testing::Scene scene;
  const model::StereoRig& rig = *scene.rig;
  Blobs3DMeasurement m = flat_disparity(rig, 2.0);
  const double measured = m.fx_baseline / (std::lround(16.0 * m.fx_baseline / 2.0) / 16.0);
  const Eigen::Vector3d a(0.0, 0.3, 2.5), b(0.0, -0.2, 2.5);
  EXPECT_NEAR(*measured_depth_along(a, b, rig, m), measured, 1e-9);
  // A nearer object over the lower third of the segment leaves the median where it was.
  const Eigen::Vector2d pa = rig.project_left(a), pb = rig.project_left(b);
  const int lower = cvRound(pa.y() - (pa.y() - pb.y()) / 3.0);
  m.disparity(cv::Rect(0, lower, m.disparity.cols, m.disparity.rows - lower))
      .setTo(cv::Scalar(std::lround(16.0 * m.fx_baseline / 1.0)));
  EXPECT_NEAR(*measured_depth_along(a, b, rig, m), measured, 1e-9);
  m.disparity.setTo(cv::Scalar(-16));
  EXPECT_FALSE(measured_depth_along(a, b, rig, m).has_value());
  m.disparity.release();
  EXPECT_FALSE(measured_depth_along(a, b, rig, m).has_value());
}

TEST(BodyDepth, APalmBehindANearerSurfaceCostsTheOccludedConstantInTheSkinCue) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  Blobs3DMeasurement m = model_disparity(scene, truth);
  model::ModelView view;
  scene.project(truth, model::PartMask::kFullBody, view);
  ASSERT_TRUE(view.cameras[0].hand_l_visible);
  // A table 0.5 m in front of the person, over the left palm only.
  const Eigen::Vector3d palm_C = scene.T_W_C.inverse() * view.hand_l_W;
  const Eigen::Vector2f palm_px = view.cameras[0].hand_l;
  m.disparity(cv::Rect(cvRound(palm_px.x()) - 8, cvRound(palm_px.y()) - 8, 17, 17))
      .setTo(cv::Scalar(std::lround(16.0 * m.fx_baseline / (palm_C.z() - 0.5))));
  // No skin anywhere: every visible part costs the truncation in cue sd.
  CuesConfig config;
  config.cues = {"sd", "3d"};
  SkinMeasurement sd;
  sd.distance.create(scene.rig->processing_size(), CV_32F);
  sd.distance.setTo(static_cast<float>(config.sd.truncate_px));
  sd.truncate_px = static_cast<float>(config.sd.truncate_px);
  sd.hidden_part_px = static_cast<float>(config.sd.hidden_part_px);
  sd.occluded_hand_px = static_cast<float>(config.sd.occluded_hand_px);
  sd.valid = true;
  FrameMeasurements frame;
  frame.sd = &sd;
  frame.blobs3d = &m;
  frame.T_W_C = scene.T_W_C;
  const auto skin_distance = [&](const CuesConfig& c, bool locked) {
    CueLikelihood likelihood(*scene.body, *scene.projector, c);
    frame.mode = locked ? ScoringMode::kTrack : ScoringMode::kSearch;
    likelihood.set_frame(frame);
    CueTerms terms;
    likelihood.evaluate(truth, model::PartMask::kFullBody, &terms);
    EXPECT_TRUE(terms.present[static_cast<int>(Cue::kSkin)]);
    return terms.distance[static_cast<int>(Cue::kSkin)];
  };
  const float t = sd.truncate_px;
  EXPECT_NEAR(skin_distance(config, true), (2.0f * t + sd.occluded_hand_px) / 3.0f, 1e-4);
  // While searching as well, but not with the option off.
  EXPECT_NEAR(skin_distance(config, false), (2.0f * t + sd.occluded_hand_px) / 3.0f, 1e-4);
  CuesConfig off = config;
  off.blobs3d.scene_occlusion = false;
  EXPECT_NEAR(skin_distance(off, true), t, 1e-4);
  // A palm on skin shows itself, whatever the map says in front of it.
  sd.distance.setTo(0.0f);
  EXPECT_NEAR(skin_distance(config, true), 0.0f, 1e-4);
}

}  // namespace
}  // namespace hmc::cues
