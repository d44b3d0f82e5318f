// The pose refiner (issue 26, item 3): its analytic gradient against central differences of its
// cost, and Levenberg-Marquardt converging from a perturbed pose onto the body whose depth map
// it is given. The depth map is the model itself, drawn by z-buffering dense samples of its
// cones' surfaces through a pinhole camera.
#include "pipeline/tracker/pose_refiner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace hmc::pipeline {
namespace {

constexpr double kF = 300.0, kCx = 160.0, kCy = 120.0;

// The person region of `x` seen by a camera at the W origin looking along +z (T_C_W = I).
cues::PersonMeasurement draw_person(const model::BodyModel& body, const model::State& x) {
  cues::PersonMeasurement m;
  m.fx = m.fy = kF;
  m.cx = kCx;
  m.cy = kCy;
  m.depth = cv::Mat::zeros(240, 320, CV_32F);
  const model::Pose pose = body.pose(x);
  for (int s = 0; s < model::kSegmentCount; ++s) {
    const model::Cone& c = body.cones()[static_cast<std::size_t>(s)];
    for (int i = 0; i <= 200; ++i) {
      const double t = i / 200.0, y = c.y0 + t * (c.y1 - c.y0), r = c.r0 + t * (c.r1 - c.r0);
      for (int j = 0; j < 180; ++j) {
        const double a = 2.0 * M_PI * j / 180.0;
        const Eigen::Vector3d p =
            pose.T_W_S[static_cast<std::size_t>(s)] *
            Eigen::Vector3d(r * std::cos(a), y, c.depth_ratio * r * std::sin(a));
        const int u = static_cast<int>(std::lround(kF * p.x() / p.z() + kCx));
        const int v = static_cast<int>(std::lround(kF * p.y() / p.z() + kCy));
        if (u < 0 || v < 0 || u >= 320 || v >= 240) continue;
        float& z = m.depth.at<float>(v, u);
        if (z == 0.0f || p.z() < z) z = static_cast<float>(p.z());
      }
    }
  }
  cv::Mat mask = m.depth > 0.0f;
  m.labels = cv::Mat::zeros(240, 320, CV_8U);
  m.labels.setTo(1, mask);
  cv::Mat outside = mask == 0;
  cv::distanceTransform(outside, m.best_distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cues::PersonCandidate person;
  person.box = cv::boundingRect(mask);
  person.label = 1;
  person.pixels = cv::countNonZero(mask);
  person.distance_m = x[model::kTorsoZ];
  m.candidates.push_back(person);
  return m;
}

// Both arms raised sideways above the shoulders (where the refiner takes its points: the
// region's upper half), the elbows bent, the torso a little turned.
model::State reaching_pose(const model::BodyModel& body) {
  model::State x = body.neutral_state(2.5);
  x[model::kTorsoYaw] = 0.15;
  x[model::kShoulderLAbd] = 1.7;
  x[model::kShoulderRAbd] = 1.5;
  x[model::kShoulderLFlex] = 0.3;
  x[model::kElbowL] = 0.8;
  x[model::kElbowR] = 0.5;
  return x;
}

model::State perturbed(const model::State& x) {
  model::State y = x;
  y[model::kTorsoX] += 0.03;
  y[model::kTorsoY] -= 0.03;
  y[model::kTorsoZ] += 0.04;
  y[model::kTorsoYaw] += 0.1;
  y[model::kShoulderLAbd] -= 0.15;
  y[model::kShoulderRFlex] += 0.15;
  y[model::kElbowL] += 0.2;
  return y;
}

double mean_joint_error(const model::BodyModel& body, const model::State& a,
                        const model::State& b) {
  const model::Pose pa = body.pose(a), pb = body.pose(b);
  double sum = 0.0;
  for (int j = 0; j < model::kJointCount; ++j) {
    sum += (pa.joints[static_cast<std::size_t>(j)] - pb.joints[static_cast<std::size_t>(j)]).norm();
  }
  return sum / static_cast<double>(model::kJointCount);
}

TEST(PoseRefiner, GradientMatchesCentralDifferencesOfTheCost) {
  const model::BodyModel body;
  const model::State truth = reaching_pose(body);
  const cues::PersonMeasurement person = draw_person(body, truth);
  const model::State x0 = perturbed(truth);
  PoseRefiner refiner(body, PoseRefinerConfig{});
  RefineOutput out;
  refiner.refine({&person, 0, x0, Eigen::Isometry3d::Identity()}, out);  // samples the points
  ASSERT_GT(out.points, 50);
  // Away from the prior's centre, so that its part of the gradient is not all there is.
  model::State x = x0;
  x[model::kShoulderRAbd] -= 0.05;
  x[model::kTorsoZ] -= 0.01;
  model::State gradient;
  const double c = refiner.cost(x, x0, Eigen::Isometry3d::Identity(), person, &gradient);
  EXPECT_NEAR(c, refiner.cost(x, x0, Eigen::Isometry3d::Identity(), person), 1e-9 * c);
  const double h = 1e-6;
  for (int k = 0; k < model::kStateDim; ++k) {
    model::State up = x, down = x;
    up[k] += h;
    down[k] -= h;
    const double numeric = (refiner.cost(up, x0, Eigen::Isometry3d::Identity(), person) -
                            refiner.cost(down, x0, Eigen::Isometry3d::Identity(), person)) /
                           (2.0 * h);
    EXPECT_NEAR(gradient[k], numeric, 1e-3 * std::max(1.0, std::abs(numeric)))
        << model::kStateNames[static_cast<std::size_t>(k)];
  }
  EXPECT_GT(gradient.norm(), 100.0) << "a gradient of nothing but the prior";
}

TEST(PoseRefiner, ConvergesFromAPerturbedPoseOntoTheDrawnBody) {
  const model::BodyModel body;
  const model::State truth = reaching_pose(body);
  const cues::PersonMeasurement person = draw_person(body, truth);
  const model::State x0 = perturbed(truth);
  PoseRefinerConfig config;
  config.iterations = 20;
  // A loose prior: what is tested is the optimiser reaching the bottom of the data's basin.
  config.prior_position_m = 1.0;
  config.prior_angle_rad = 3.0;
  PoseRefiner refiner(body, config);
  RefineOutput out;
  refiner.refine({&person, 0, x0, Eigen::Isometry3d::Identity()}, out);
  ASSERT_TRUE(out.refined);
  EXPECT_LT(out.cost_after, out.cost_before);
  const double before = mean_joint_error(body, x0, truth);
  const double after = mean_joint_error(body, out.state, truth);
  EXPECT_GT(before, 0.05);
  EXPECT_LT(after, 0.3 * before) << "mean joint error " << before << " -> " << after << " m";
  EXPECT_TRUE(body.limits().contains(out.state));
  // The same input, the same output.
  RefineOutput again;
  refiner.refine({&person, 0, x0, Eigen::Isometry3d::Identity()}, again);
  EXPECT_EQ(again.state, out.state);
}

TEST(PoseRefiner, LeavesTheEstimateAloneWithoutAPersonRegion) {
  const model::BodyModel body;
  const model::State x0 = reaching_pose(body);
  cues::PersonMeasurement nobody;
  nobody.fx = nobody.fy = kF;
  PoseRefiner refiner(body, PoseRefinerConfig{});
  RefineOutput out;
  refiner.refine({&nobody, 0, x0, Eigen::Isometry3d::Identity()}, out);
  EXPECT_FALSE(out.refined);
  EXPECT_EQ(out.state, x0);
  EXPECT_EQ(out.points, 0);
}

}  // namespace
}  // namespace hmc::pipeline
