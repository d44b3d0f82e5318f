// The proposal stage (src/pipeline/tracker/proposal_stage.h): given a frame's detections and
// person regions, which proposals the filter gets for each track status.
#include "pipeline/tracker/proposal_stage.h"

#include <gtest/gtest.h>

#include <cmath>

namespace hmc::pipeline {
namespace {

using model::State;

class ProposalStageTest : public ::testing::Test {
 protected:
  ProposalStageTest() : body_(config_.body) {
    // A head 2.5 m ahead with a second head-sized blob beside it, and two hand blobs at the
    // test person's hands.
    detections_.head_W = Eigen::Vector3d(0.0, -0.5, 2.5);
    detections_.head_candidates_W[0] = *detections_.head_W;
    detections_.head_candidates_W[1] = Eigen::Vector3d(0.8, -0.4, 3.0);
    detections_.head_candidate_count = 2;
    State arms = body_.neutral_state(2.5);
    arms[model::kShoulderLFlex] = 1.2;
    arms[model::kShoulderRAbd] = 1.3;
    const model::Pose pose = body_.pose(arms);
    detections_.hand_candidates_W[0] = pose.hand_centre_l;
    detections_.hand_candidates_W[1] = pose.hand_centre_r;
    detections_.hand_candidate_count = 2;
    // Two person regions, one too weak to count.
    cues::PersonCandidate strong;
    strong.top_C = Eigen::Vector3d(-1.0, -0.8, 3.5);
    strong.score = 0.9;
    cues::PersonCandidate weak;
    weak.top_C = Eigen::Vector3d(1.0, -0.8, 4.0);
    weak.score = config_.monitor.min_person_score / 2;
    person_.candidates = {strong, weak};
  }

  ProposalInput input(pf::TrackStatus status) const {
    ProposalInput in;
    in.status = status;
    in.last = body_.neutral_state(2.5);
    in.detections = &detections_;
    in.person = &person_;
    in.T_W_C = T_W_C_;
    return in;
  }

  // Where a head proposal's mean puts the face skin, W.
  Eigen::Vector3d face_of_mean(const pf::Proposal& p) const {
    const State mean = Eigen::Map<const State>(p.mean.data());
    return body_.pose(mean).face_skin;
  }

  TrackerConfig config_;
  model::BodyModel body_;
  cues::Detections detections_;
  cues::PersonMeasurement person_;
  Eigen::Isometry3d T_W_C_ = Eigen::Isometry3d(Eigen::Translation3d(0.1, 0.0, 0.0));
};

TEST_F(ProposalStageTest, SearchingProposesABodyUnderEachHeadAndEachStrongPersonRegion) {
  const ProposalStage stage(body_, config_);
  ProposalSet out;
  stage.process(input(pf::TrackStatus::kSearching), out);
  // Two head blobs, then the strong region only.
  ASSERT_EQ(out.head_count, 3);
  EXPECT_EQ(out.tracking_count, 0);
  EXPECT_LT((face_of_mean(out.head[0]) - detections_.head_candidates_W[0]).norm(), 1e-9);
  EXPECT_LT((face_of_mean(out.head[1]) - detections_.head_candidates_W[1]).norm(), 1e-9);
  const Eigen::Vector3d region_face = face_of(person_.candidates[0], config_.monitor, T_W_C_);
  EXPECT_LT((face_of_mean(out.head[2]) - region_face).norm(), 1e-9);
  // Whole-body proposals: every component is drawn, the arms with the configured spread.
  EXPECT_EQ(out.head[0].spread[model::kTorsoYaw], config_.init.proposal_yaw_spread_rad);
  EXPECT_EQ(out.head[0].spread[model::kElbowL], config_.init.proposal_arm_spread_rad);
  EXPECT_EQ(out.heads().size(), 3u);
  EXPECT_TRUE(out.tracking_moves().empty());
}

TEST_F(ProposalStageTest, LostProposesLikeSearchingAndTheCountsFollowTheConfig) {
  config_.init.max_head_proposals = 1;
  config_.monitor.max_person_proposals = 0;
  const ProposalStage stage(body_, config_);
  ProposalSet out;
  stage.process(input(pf::TrackStatus::kLost), out);
  ASSERT_EQ(out.head_count, 1);
  EXPECT_LT((face_of_mean(out.head[0]) - *detections_.head_W).norm(), 1e-9);
}

// Whether a face labelled the head does not matter: every head candidate is proposed.
TEST_F(ProposalStageTest, EveryHeadCandidateIsProposedWhileSearching) {
  config_.monitor.enabled = false;
  const ProposalStage stage(body_, config_);
  ProposalSet out;
  stage.process(input(pf::TrackStatus::kSearching), out);
  EXPECT_EQ(out.head_count, 2);
}

TEST_F(ProposalStageTest, TrackingGivesTheTrackingProposersMovesAndNoHeads) {
  const ProposalStage stage(body_, config_);
  ProposalSet out;
  // The same output reused: a searching frame's heads are gone on the tracking frame.
  stage.process(input(pf::TrackStatus::kSearching), out);
  ASSERT_GT(out.head_count, 0);
  const ProposalInput in = input(pf::TrackStatus::kTracking);
  stage.process(in, out);
  EXPECT_EQ(out.head_count, 0);
  std::array<pf::Proposal, TrackingProposer::kMaxProposals> expected{};
  const int n = TrackingProposer(body_, config_.init)
                    .propose(in.last, detections_, T_W_C_.translation(), expected);
  ASSERT_GT(n, 0) << "two hand blobs in reach: at least the hand proposals";
  ASSERT_EQ(out.tracking_count, n);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(out.tracking[i].dims_mask, expected[i].dims_mask) << i;
    EXPECT_EQ(out.tracking[i].mean, expected[i].mean) << i;
    EXPECT_EQ(out.tracking[i].spread, expected[i].spread) << i;
  }
}

}  // namespace
}  // namespace hmc::pipeline
