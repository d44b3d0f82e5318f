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

// Two hand blobs and a third out of reach: each arm goes onto a different one of the two, the
// torso is untouched, and the far blob is left out.
TEST(ArmReachTest, PairPutsTheTwoHandsOnTwoDifferentBlobs) {
  const BodyModel body;
  const JointLimits& limits = body.limits();
  std::mt19937 rng(9);
  int paired = 0, trials = 0;
  for (int trial = 0; trial < 40; ++trial) {
    State truth = body.neutral_state(2.5);
    for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
      for (const int d : arm_indices(arm)) {
        std::uniform_real_distribution<double> u(limits.min[d], limits.max[d]);
        truth[d] = u(rng);
      }
    }
    const Pose pose = body.pose(truth);
    // Hands closer than a palm are one blob to the skin cue; skip such draws.
    if ((pose.hand_centre_l - pose.hand_centre_r).norm() < 0.1) continue;
    const std::array<Eigen::Vector3d, 3> blobs{
        pose.hand_centre_r, pose.joints[kHeadJoint] + Eigen::Vector3d(2, 0, 0), pose.hand_centre_l};
    // Start from both arms hanging: neither is on a blob.
    State x = body.neutral_state(2.5);
    const State start = x;
    const ArmPair pair = reach_arm_pair(body, blobs, 0.05, x);
    ++trials;
    for (const int d : {kTorsoX, kTorsoY, kTorsoZ, kTorsoYaw, kTorsoPitch, kTorsoRoll})
      EXPECT_EQ(x[d], start[d]) << "component " << d;
    // A few hands sit where the limits leave the solver a narrow corridor (see above).
    if (!pair.both()) continue;
    ++paired;
    EXPECT_NE(pair.left, pair.right);
    EXPECT_NE(pair.left, 1);
    EXPECT_NE(pair.right, 1);
    const Pose reached = body.pose(x);
    EXPECT_LT((reached.hand_centre_l - blobs[pair.left]).norm(), 0.05);
    EXPECT_LT((reached.hand_centre_r - blobs[pair.right]).norm(), 0.05);
  }
  EXPECT_GE(paired, trials * 9 / 10) << paired << " of " << trials;
}

// One reachable blob: one arm takes it and the other keeps its angles; none: nothing moves.
TEST(ArmReachTest, PairLeavesAnArmWithoutABlobAsItIs) {
  const BodyModel body;
  State x = body.neutral_state(2.5);
  const State start = x;
  const Eigen::Vector3d shoulder_l = body.pose(x).joints[kShoulderL];
  const std::array<Eigen::Vector3d, 1> one{shoulder_l + Eigen::Vector3d(0.3, -0.2, -0.3)};
  const ArmPair pair = reach_arm_pair(body, one, 0.05, x);
  EXPECT_FALSE(pair.both());
  ASSERT_TRUE(pair.left == 0 || pair.right == 0);
  const Arm moved = pair.left == 0 ? Arm::kLeft : Arm::kRight;
  const Arm kept = moved == Arm::kLeft ? Arm::kRight : Arm::kLeft;
  EXPECT_LT((hand(body.pose(x), moved) - one[0]).norm(), 0.05);
  for (const int d : arm_indices(kept)) EXPECT_EQ(x[d], start[d]) << "component " << d;

  State y = start;
  const std::array<Eigen::Vector3d, 1> far{shoulder_l + Eigen::Vector3d(0, 0, -3)};
  const ArmPair none = reach_arm_pair(body, far, 0.05, y);
  EXPECT_EQ(none.left, -1);
  EXPECT_EQ(none.right, -1);
  EXPECT_EQ(y, start);
}

}  // namespace
}  // namespace hmc::model
