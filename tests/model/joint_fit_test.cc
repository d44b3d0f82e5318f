// Inverse kinematics (model/joint_fit.h): joints made by the body model are fitted back to
// the state; joints the model cannot reach leave a residual; unknown joints are ignored.
#include "model/joint_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "model/body_model.h"

namespace hmc::model {
namespace {

State bent_state() {
  State x = State::Zero();
  x << 0.1, 0.3, 2.4, 0.3, 0.15, -0.1, 0.9, 0.4, 0.3, 0.2, 1.1, -0.4, 1.2, 0.7;
  return x;
}

JointSet joints_of(const BodyModel& body, const State& x) { return body.pose(x).joints; }

TEST(JointFit, FitsModelJointsBackToTheState) {
  const BodyModel body;
  const State truth = bent_state();
  const JointSet target = joints_of(body, truth);
  const JointFit fit = fit_state_to_joints(body, target, analytic_state_from_joints(body, target));
  EXPECT_LT(fit.rms_m, 1e-3);
  for (int j = 0; j < kJointCount; ++j) EXPECT_LT(fit.residual_m[j], 1e-3) << j;
  // With both elbows bent every state component is determined by the joints.
  for (int i = 0; i < kStateDim; ++i) EXPECT_NEAR(fit.state[i], truth[i], 1e-3) << i;
}

TEST(JointFit, AnalyticStartRecoversTheStateOfModelJoints) {
  const BodyModel body;
  const State truth = bent_state();
  const State x = analytic_state_from_joints(body, joints_of(body, truth));
  for (int i = 0; i < kStateDim; ++i) EXPECT_NEAR(x[i], truth[i], 1e-6) << i;
}

TEST(JointFit, TheFitterFollowsASequenceFromThePreviousFrame) {
  const BodyModel body;
  TruthFitter fitter(body);
  State x = bent_state();
  for (int k = 0; k < 20; ++k) {
    x[kShoulderLFlex] += 0.05;
    x[kElbowR] += 0.03;
    x[kTorsoYaw] -= 0.02;
    const JointFit fit = fitter.fit(joints_of(body, x));
    ASSERT_LT(fit.rms_m, 1e-3) << k;
    EXPECT_NEAR(fit.state[kShoulderLFlex], x[kShoulderLFlex], 1e-3);
  }
}

TEST(JointFit, StatesOutsideTheLimitsLeaveAFloor) {
  const BodyModel body;
  JointSet target = joints_of(body, bent_state());
  // A wrist 20 cm further from its elbow than the forearm reaches.
  target[kWristL] += 0.2 * (target[kWristL] - target[kElbowLJoint]).normalized();
  const JointFit fit = fit_state_to_joints(body, target, analytic_state_from_joints(body, target));
  EXPECT_GT(fit.residual_m[kWristL], 0.05);
  EXPECT_TRUE(body.limits().contains(fit.state));
}

TEST(JointFit, UnknownJointsAreIgnored) {
  const BodyModel body;
  const State truth = bent_state();
  JointSet target = joints_of(body, truth);
  target[kHeadJoint].setConstant(std::numeric_limits<double>::quiet_NaN());
  TruthFitter fitter(body);
  const JointFit fit = fitter.fit(target);
  EXPECT_LT(fit.rms_m, 1e-3);
  EXPECT_TRUE(std::isnan(fit.residual_m[kHeadJoint]));
}

}  // namespace
}  // namespace hmc::model
