#include "model/arm_reach.h"

#include <gtest/gtest.h>

#include <random>

#include "model/body_model.h"

namespace hmc::model {
namespace {

const Eigen::Vector3d& hand(const Pose& p, Arm arm) {
  return arm == Arm::kLeft ? p.hand_centre_l : p.hand_centre_r;
}

// Targets made by forward kinematics of random arms within the limits are reachable; from a
// different arm the solver must get there to millimetres, touching nothing but that arm.
TEST(ArmReachTest, ReachesHandsOfRandomArmsAndLeavesTheRestAlone) {
  const BodyModel body;
  const JointLimits& limits = body.limits();
  std::mt19937 rng(3);
  int reached = 0, trials = 0;
  for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
    for (int k = 0; k < 100; ++k) {
      State truth = body.neutral_state(2.5);
      State start = truth;
      for (const int d : arm_indices(arm)) {
        std::uniform_real_distribution<double> u(limits.min[d], limits.max[d]);
        truth[d] = u(rng);
        start[d] = u(rng);
      }
      std::uniform_real_distribution<double> yaw(-1.0, 1.0);
      truth[kTorsoYaw] = start[kTorsoYaw] = yaw(rng);
      const Eigen::Vector3d target = hand(body.pose(truth), arm);
      State x = start;
      const double miss = reach(body, arm, target, x);
      EXPECT_NEAR(miss, (hand(body.pose(x), arm) - target).norm(), 1e-9);
      EXPECT_TRUE(limits.contains(x));
      for (int d = 0; d < kStateDim; ++d) {
        bool arm_dim = false;
        for (const int a : arm_indices(arm)) arm_dim |= a == d;
        if (!arm_dim) {
          EXPECT_EQ(x[d], start[d]) << "component " << d;
        }
      }
      ++trials;
      if (miss < 0.005) ++reached;
      EXPECT_LT(miss, 0.03);
    }
  }
  // A few targets sit where the limits leave a narrow corridor the damped steps crawl along.
  EXPECT_GE(reached, trials * 95 / 100) << reached << " of " << trials;
}

// A target beyond reach: the arm points at it as far as it goes.
TEST(ArmReachTest, StretchesTowardsATargetOutOfReach) {
  const BodyModel body;
  State x = body.neutral_state(2.5);
  const Pose pose = body.pose(x);
  const Eigen::Vector3d shoulder = pose.joints[kShoulderR];
  const Eigen::Vector3d direction = Eigen::Vector3d(-1.0, -0.3, -0.5).normalized();
  const Eigen::Vector3d target = shoulder + 2.0 * direction;
  const double miss = reach(body, Arm::kRight, target, x);
  const Pose reached = body.pose(x);
  const Eigen::Vector3d to_hand = reached.hand_centre_r - shoulder;
  EXPECT_GT(miss, 1.0);
  EXPECT_LT(x[kElbowR], 0.2) << "a stretched arm has a straight elbow";
  EXPECT_GT(to_hand.normalized().dot(direction), 0.97);
}

}  // namespace
}  // namespace hmc::model
