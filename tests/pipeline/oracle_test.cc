#include "pipeline/eval/oracle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "../common/temp_dir.h"
#include "model/body_model.h"

namespace hmc::pipeline {
namespace {

model::State bent_state() {
  model::State x = model::State::Zero();
  x << 0.1, 0.3, 2.4, 0.3, 0.15, -0.1, 0.9, 0.4, 0.3, 0.2, 1.1, -0.4, 1.2, 0.7;
  return x;
}

JointSet joints_of(const model::BodyModel& body, const model::State& x) {
  return body.pose(x).joints;
}

TEST(Oracle, FitsModelJointsBackToTheState) {
  const model::BodyModel body;
  const model::State truth = bent_state();
  const JointSet target = joints_of(body, truth);
  const JointFit fit = fit_state_to_joints(body, target, analytic_state_from_joints(body, target));
  EXPECT_LT(fit.rms_m, 1e-3);
  for (int j = 0; j < model::kJointCount; ++j) EXPECT_LT(fit.residual_m[j], 1e-3) << j;
  // With both elbows bent every state component is determined by the joints.
  for (int i = 0; i < model::kStateDim; ++i) EXPECT_NEAR(fit.state[i], truth[i], 1e-3) << i;
}

TEST(Oracle, AnalyticStartRecoversTheStateOfModelJoints) {
  const model::BodyModel body;
  const model::State truth = bent_state();
  const model::State x = analytic_state_from_joints(body, joints_of(body, truth));
  for (int i = 0; i < model::kStateDim; ++i) EXPECT_NEAR(x[i], truth[i], 1e-6) << i;
}

TEST(Oracle, TrackerFitsASequenceFromThePreviousFrame) {
  const model::BodyModel body;
  TruthFitter fitter(body);
  model::State x = bent_state();
  for (int k = 0; k < 20; ++k) {
    x[model::kShoulderLFlex] += 0.05;
    x[model::kElbowR] += 0.03;
    x[model::kTorsoYaw] -= 0.02;
    const JointFit fit = fitter.fit(joints_of(body, x));
    ASSERT_LT(fit.rms_m, 1e-3) << k;
    EXPECT_NEAR(fit.state[model::kShoulderLFlex], x[model::kShoulderLFlex], 1e-3);
  }
}

TEST(Oracle, StatesOutsideTheLimitsLeaveAFloor) {
  const model::BodyModel body;
  JointSet target = joints_of(body, bent_state());
  // A wrist 20 cm further from its elbow than the forearm reaches.
  target[model::kWristL] +=
      0.2 * (target[model::kWristL] - target[model::kElbowLJoint]).normalized();
  const JointFit fit = fit_state_to_joints(body, target, analytic_state_from_joints(body, target));
  EXPECT_GT(fit.residual_m[model::kWristL], 0.05);
  EXPECT_TRUE(body.limits().contains(fit.state));
}

TEST(Oracle, UnknownJointsAreIgnored) {
  const model::BodyModel body;
  const model::State truth = bent_state();
  JointSet target = joints_of(body, truth);
  target[model::kHeadJoint].setConstant(std::numeric_limits<double>::quiet_NaN());
  TruthFitter fitter(body);
  const JointFit fit = fitter.fit(target);
  EXPECT_LT(fit.rms_m, 1e-3);
  EXPECT_TRUE(std::isnan(fit.residual_m[model::kHeadJoint]));
}

TEST(Oracle, ReadsTheStatesOfAPoseFile) {
  const test_support::TempDir dir("hmc_oracle_");
  const std::filesystem::path file = dir.path() / "poses.jsonl";
  {
    std::ofstream out(file);
    out << R"({"seq":3,"status":"tracking","state":[0,1,2,3,4,5,6,7,8,9,10,11,12,13],"joints":{}})"
        << "\n"
        << R"({"seq":4,"status":"lost","state":[1,1,1,1,1,1,1,1,1,1,1,1,1,1]})"
        << "\n";
  }
  const std::map<uint64_t, model::State> states = read_pose_states(file);
  ASSERT_EQ(states.size(), 2u);
  EXPECT_EQ(states.at(3)[13], 13.0);
  EXPECT_EQ(states.at(4)[0], 1.0);
  {
    std::ofstream out(file);
    out << R"({"seq":5,"state":[1,2]})"
        << "\n";
  }
  EXPECT_THROW(read_pose_states(file), std::runtime_error);
}

}  // namespace
}  // namespace hmc::pipeline
