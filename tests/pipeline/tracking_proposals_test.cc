// The tracker's proposals while tracking (src/pipeline/tracker/tracking_proposals.h): what each
// kind moves, where it puts the body, and when it is left out.
#include "pipeline/tracker/tracking_proposals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "model/arm_reach.h"

namespace hmc::pipeline {
namespace {

using model::State;

constexpr std::uint32_t kYawBit = std::uint32_t{1} << model::kTorsoYaw;

// The particle `last` after a proposal's mean replaced the components it sets.
State apply(const pf::Proposal& p, const State& last) {
  State x = last;
  for (int d = 0; d < model::kStateDim; ++d) {
    if ((p.dims_mask >> d) & 1u) x[d] = p.mean[d];
  }
  return x;
}

std::uint32_t arm_bits(model::Arm arm) {
  std::uint32_t bits = 0;
  for (const int d : model::arm_indices(arm)) bits |= std::uint32_t{1} << d;
  return bits;
}

class TrackingProposerTest : public ::testing::Test {
 protected:
  TrackingProposerTest() {
    // A person 2.5 m straight ahead, facing the camera, the left hand reaching forward and the
    // right arm raised sideways: the hand blobs.
    State truth = body_.neutral_state(2.5);
    truth[model::kShoulderLFlex] = 1.2;
    truth[model::kElbowL] = 0.6;
    truth[model::kShoulderRAbd] = 1.3;
    truth[model::kElbowR] = 0.4;
    const model::Pose pose = body_.pose(truth);
    detections_.hand_candidates_W[0] = pose.hand_centre_r;
    detections_.hand_candidates_W[1] = pose.hand_centre_l;
    detections_.hand_candidate_count = 2;
    truth_ = truth;
  }

  std::vector<pf::Proposal> propose(const State& last) {
    std::array<pf::Proposal, TrackingProposer::kMaxProposals> out{};
    const TrackingProposer proposer(body_, config_);
    const int n = proposer.propose(last, detections_, Eigen::Vector3d::Zero(), out);
    EXPECT_LE(n, TrackingProposer::kMaxProposals);
    return {out.begin(), out.begin() + n};
  }

  // The proposals that turn the torso.
  static std::vector<pf::Proposal> turns(const std::vector<pf::Proposal>& all) {
    std::vector<pf::Proposal> out;
    for (const pf::Proposal& p : all)
      if (p.dims_mask & kYawBit) out.push_back(p);
    return out;
  }

  // True when each hand of `x` is within `tol` of a different hand blob.
  bool hands_on_distinct_blobs(const State& x, double tol) const {
    const model::Pose pose = body_.pose(x);
    const Eigen::Vector3d& a = detections_.hand_candidates_W[0];
    const Eigen::Vector3d& b = detections_.hand_candidates_W[1];
    const auto near = [tol](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
      return (p - q).norm() < tol;
    };
    return (near(pose.hand_centre_l, a) && near(pose.hand_centre_r, b)) ||
           (near(pose.hand_centre_l, b) && near(pose.hand_centre_r, a));
  }

  model::BodyModel body_;
  InitConfig config_;
  cues::Detections detections_;
  State truth_;
};

// Locked 0.7 rad off facing the camera: one proposal at the mirror yaw, one facing the camera,
// both with the head where it was and both hands on the blobs.
TEST_F(TrackingProposerTest, TurnsTheTorsoToTheMirrorYawAndToFaceTheCamera) {
  // Hands low in front of the hips, where an arm reaches from either turn.
  State truth = body_.neutral_state(2.5);
  for (const model::Arm arm : {model::Arm::kLeft, model::Arm::kRight}) {
    const std::array<int, 4> d = model::arm_indices(arm);
    truth[d[0]] = 0.5;  // flexion
    truth[d[1]] = 0.2;  // abduction
    truth[d[3]] = 0.9;  // elbow
  }
  const model::Pose pose = body_.pose(truth);
  detections_.hand_candidates_W[0] = pose.hand_centre_r;
  detections_.hand_candidates_W[1] = pose.hand_centre_l;
  const State last = body_.turn_keeping_head(truth, 0.7);
  const Eigen::Vector3d head_W = body_.pose(last).joints[model::kHeadJoint];
  const double facing = model::BodyModel::facing_yaw(head_W, Eigen::Vector3d::Zero());
  const std::vector<pf::Proposal> turned = turns(propose(last));
  ASSERT_EQ(turned.size(), 2u);
  EXPECT_NEAR(turned[0].mean[model::kTorsoYaw], facing - (0.7 - facing), 1e-9);
  EXPECT_NEAR(turned[1].mean[model::kTorsoYaw], facing, 1e-9);
  for (const pf::Proposal& p : turned) {
    EXPECT_EQ(p.spread[model::kTorsoYaw], config_.turn_proposal_spread_rad);
    const State x = apply(p, last);
    EXPECT_LT((body_.pose(x).joints[model::kHeadJoint] - head_W).norm(), 1e-9);
    // Pitch and roll stay; both arms are redrawn, on the blobs.
    EXPECT_EQ(p.dims_mask & (std::uint32_t{1} << model::kTorsoPitch), 0u);
    EXPECT_EQ(p.dims_mask & arm_bits(model::Arm::kLeft), arm_bits(model::Arm::kLeft));
    EXPECT_EQ(p.dims_mask & arm_bits(model::Arm::kRight), arm_bits(model::Arm::kRight));
    EXPECT_TRUE(hands_on_distinct_blobs(x, config_.hand_proposal_max_miss_m));
  }
}

TEST_F(TrackingProposerTest, NoTurnWhileFacingTheCameraOrWhenSwitchedOff) {
  EXPECT_TRUE(
      turns(propose(body_.turn_keeping_head(truth_, 0.5 * config_.turn_proposal_min_rad))).empty());
  config_.turn_proposals = false;
  EXPECT_TRUE(turns(propose(body_.turn_keeping_head(truth_, 0.7))).empty());
}

// Both arms on the wrong blobs (crossed) or nowhere: one proposal moves exactly the two arms
// onto the two blobs; with a single blob there is none.
TEST_F(TrackingProposerTest, PairProposalMovesBothArmsOntoTwoBlobs) {
  const State last = body_.neutral_state(2.5);
  const std::uint32_t both_arms = arm_bits(model::Arm::kLeft) | arm_bits(model::Arm::kRight);
  const auto pairs = [&](const std::vector<pf::Proposal>& all) {
    std::vector<pf::Proposal> out;
    for (const pf::Proposal& p : all)
      if (p.dims_mask == both_arms) out.push_back(p);
    return out;
  };
  const std::vector<pf::Proposal> found = pairs(propose(last));
  ASSERT_EQ(found.size(), 1u);
  EXPECT_TRUE(hands_on_distinct_blobs(apply(found[0], last), config_.hand_proposal_max_miss_m));
  EXPECT_FALSE(hands_on_distinct_blobs(last, config_.hand_proposal_max_miss_m));

  detections_.hand_candidate_count = 1;
  EXPECT_TRUE(pairs(propose(last)).empty());
  detections_.hand_candidate_count = 2;
  config_.pair_proposal = false;
  EXPECT_TRUE(pairs(propose(last)).empty());
}

// Single-arm proposals: each arm onto each blob it reaches, nothing else moved.
TEST_F(TrackingProposerTest, HandProposalsMoveOneArmOntoOneBlob) {
  config_.turn_proposals = false;
  config_.pair_proposal = false;
  config_.lean_proposals_rad = {0.0, 0.0, 0.0, 0.0};
  const State last = body_.neutral_state(2.5);
  const std::vector<pf::Proposal> all = propose(last);
  EXPECT_GE(all.size(), 2u);
  EXPECT_LE(all.size(), 4u);
  for (const pf::Proposal& p : all) {
    const bool left = p.dims_mask == arm_bits(model::Arm::kLeft);
    ASSERT_TRUE(left || p.dims_mask == arm_bits(model::Arm::kRight));
    const model::Pose pose = body_.pose(apply(p, last));
    const Eigen::Vector3d& hand = left ? pose.hand_centre_l : pose.hand_centre_r;
    EXPECT_LT(std::min((hand - detections_.hand_candidates_W[0]).norm(),
                       (hand - detections_.hand_candidates_W[1]).norm()),
              config_.hand_proposal_max_miss_m);
  }
}

// Lean proposals pitch the torso about the head; with lean_keeps_hands both hands stay on
// their blobs, or, with no blobs, where the last estimate had them.
TEST_F(TrackingProposerTest, LeanProposalsKeepTheHeadAndTheHands) {
  config_.turn_proposals = false;
  config_.pair_proposal = false;
  config_.hand_proposals = false;
  config_.lean_proposals_rad = {0.0, 0.2, 0.4, 0.0};
  State last = truth_;
  model::Pose before = body_.pose(last);
  constexpr std::uint32_t kPitchBit = std::uint32_t{1} << model::kTorsoPitch;
  const auto leans = [&](const std::vector<pf::Proposal>& all) {
    std::vector<State> out;
    for (const pf::Proposal& p : all)
      if (p.dims_mask & kPitchBit) out.push_back(apply(p, last));
    return out;
  };
  const auto hand_moves = [&](const State& x) {
    const model::Pose after = body_.pose(x);
    return std::max((after.hand_centre_l - before.hand_centre_l).norm(),
                    (after.hand_centre_r - before.hand_centre_r).norm());
  };

  std::vector<State> found = leans(propose(last));
  ASSERT_EQ(found.size(), 2u);
  for (std::size_t i = 0; i < found.size(); ++i) {
    const State& x = found[i];
    EXPECT_NEAR(x[model::kTorsoPitch] - last[model::kTorsoPitch], i == 0 ? 0.2 : 0.4, 1e-9);
    EXPECT_LT((body_.pose(x).joints[model::kHeadJoint] - before.joints[model::kHeadJoint]).norm(),
              1e-6);
    EXPECT_TRUE(hands_on_distinct_blobs(x, config_.hand_proposal_max_miss_m));
  }

  // No blobs: hands hanging at the sides go back where they were, as near as the nearly
  // straight arms reach from the moved shoulders.
  detections_.hand_candidate_count = 0;
  last = body_.neutral_state(2.5);
  before = body_.pose(last);
  found = leans(propose(last));
  ASSERT_EQ(found.size(), 2u);
  for (const State& x : found) EXPECT_LT(hand_moves(x), 0.04);

  // Without lean_keeps_hands the arms swing with the torso.
  config_.lean_keeps_hands = false;
  found = leans(propose(last));
  ASSERT_EQ(found.size(), 2u);
  for (const State& x : found) EXPECT_GT(hand_moves(x), 0.1);
}

TEST_F(TrackingProposerTest, WritesNoMoreThanTheOutputHolds) {
  const State last = body_.turn_keeping_head(truth_, 0.7);
  std::array<pf::Proposal, 3> out{};
  const TrackingProposer proposer(body_, config_);
  EXPECT_EQ(proposer.propose(last, detections_, Eigen::Vector3d::Zero(), out), 3);
}

}  // namespace
}  // namespace hmc::pipeline
