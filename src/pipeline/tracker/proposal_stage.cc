#include "pipeline/tracker/proposal_stage.h"

#include <algorithm>

namespace hmc::pipeline {

ProposalStage::ProposalStage(const model::BodyModel& body, const TrackerConfig& config)
    : body_(body), init_(config.init), monitor_(config.monitor), tracking_(body, config.init) {
  const model::Pose neutral = body.pose(body.neutral_state(config.init.prior_distance_m));
  face_to_pelvis_B_ = neutral.joints[model::kTorsoJoint] - neutral.face_skin;
}

pf::Proposal ProposalStage::head_proposal(const Eigen::Vector3d& face_W) const {
  model::State mean = body_.neutral_state(std::max(face_W.z(), 0.5));
  mean.head<3>() = face_W + face_to_pelvis_B_;
  model::State spread = model::State::Constant(init_.proposal_arm_spread_rad);
  spread.head<3>().setConstant(init_.proposal_position_spread_m);
  spread[model::kTorsoYaw] = init_.proposal_yaw_spread_rad;
  spread[model::kTorsoPitch] = init_.proposal_lean_spread_rad;
  spread[model::kTorsoRoll] = init_.proposal_lean_spread_rad;
  return pf::Proposal::from_state(mean, spread);
}

void ProposalStage::process(const ProposalInput& in, ProposalSet& out) const {
  out.head_count = 0;
  out.tracking_count = 0;
  const cues::Detections& d = *in.detections;
  if (in.status == pf::TrackStatus::kTracking) {
    out.tracking_count = tracking_.propose(in.last, d, in.T_W_C.translation(), out.tracking);
    return;
  }
  if (init_.use_detections && d.head_W) {
    const int n = std::min(d.head_candidate_count, init_.max_head_proposals);
    for (int i = 0; i < n; ++i) out.head[out.head_count++] = head_proposal(d.head_candidates_W[i]);
    if (out.head_count == 0) out.head[out.head_count++] = head_proposal(*d.head_W);
  }
  if (monitor_.enabled && in.person != nullptr) {
    // The body under each person region's head, whatever the skin model saw.
    int added = 0;
    for (const cues::PersonCandidate& c : in.person->candidates) {
      if (added >= monitor_.max_person_proposals ||
          out.head_count >= static_cast<int>(out.head.size()))
        break;
      if (c.score < monitor_.min_person_score) continue;
      out.head[out.head_count++] = head_proposal(face_of(c, monitor_, in.T_W_C));
      ++added;
    }
  }
}

}  // namespace hmc::pipeline
