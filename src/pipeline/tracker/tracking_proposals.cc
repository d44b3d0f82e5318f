#include "pipeline/tracker/tracking_proposals.h"

#include <array>
#include <cmath>
#include <cstdint>

#include "model/arm_reach.h"

namespace hmc::pipeline {
namespace {

// Lets `p` redraw component k of a particle around x[k] with `spread`.
void redraw(const model::State& x, int k, double spread, pf::Proposal& p) {
  p.mean[k] = x[k];
  p.spread[k] = spread;
  p.dims_mask |= std::uint32_t{1} << k;
}

// A proposal that redraws only `dims` of a particle, around `mean`, each with `spread`.
pf::Proposal partial_proposal(const model::State& mean, std::span<const int> dims, double spread) {
  pf::Proposal p = pf::Proposal::from_state(mean, model::State::Zero());
  p.dims_mask = 0;
  for (const int k : dims) redraw(mean, k, spread, p);
  return p;
}

// Adds the arms of `x` that `arms` set to `p`, each angle with `spread`.
void add_arms(const model::State& x, const model::ArmPair& arms, double spread, pf::Proposal& p) {
  for (const model::Arm arm : {model::Arm::kLeft, model::Arm::kRight}) {
    if ((arm == model::Arm::kLeft ? arms.left : arms.right) < 0) continue;
    for (const int k : model::arm_indices(arm)) redraw(x, k, spread, p);
  }
}

}  // namespace

static_assert(std::tuple_size_v<decltype(cues::Detections::hand_candidates_W)> <=
              model::kMaxArmPairCandidates);

TrackingProposer::TrackingProposer(const model::BodyModel& body, const InitConfig& config)
    : body_(body), config_(config) {}

int TrackingProposer::propose(const model::State& last, const cues::Detections& detections,
                              const Eigen::Vector3d& camera_W, std::span<pf::Proposal> out) const {
  const std::span<const Eigen::Vector3d> hands(detections.hand_candidates_W.data(),
                                               detections.hand_candidate_count);
  model::Pose pose;
  body_.pose(last, pose);
  int count = 0;
  if (config_.hand_proposals) count = hand_proposals(last, hands, out, count);
  count = lean_proposals(last, pose, hands, out, count);
  return pair_and_turn_proposals(last, pose, hands, camera_W, out, count);
}

int TrackingProposer::hand_proposals(const model::State& last,
                                     std::span<const Eigen::Vector3d> hands,
                                     std::span<pf::Proposal> out, int count) const {
  for (const model::Arm arm : {model::Arm::kLeft, model::Arm::kRight}) {
    const std::array<int, 4> dims = model::arm_indices(arm);
    for (const Eigen::Vector3d& hand : hands) {
      if (count >= static_cast<int>(out.size())) return count;
      model::State x = last;
      if (model::reach(body_, arm, hand, x) > config_.hand_proposal_max_miss_m) {
        continue;
      }
      out[count++] = partial_proposal(x, dims, config_.hand_proposal_spread_rad);
    }
  }
  return count;
}

int TrackingProposer::lean_proposals(const model::State& last, const model::Pose& last_pose,
                                     std::span<const Eigen::Vector3d> hands,
                                     std::span<pf::Proposal> out, int count) const {
  constexpr std::array<int, 4> kDims{model::kTorsoX, model::kTorsoY, model::kTorsoZ,
                                     model::kTorsoPitch};
  const model::JointLimits& limits = body_.limits();
  for (const double lean : config_.lean_proposals_rad) {
    if (lean == 0.0 || count >= static_cast<int>(out.size())) continue;
    // The head is the best-seen part, and a person bending over moves it little at first.
    model::State x = body_.lean_keeping_head(last, lean);
    // Only the pitch is checked: the estimate, a weighted mean, can sit a rounding error past a
    // limit, and the filter constrains the draws anyway.
    if (x[model::kTorsoPitch] < limits.min[model::kTorsoPitch] ||
        x[model::kTorsoPitch] > limits.max[model::kTorsoPitch]) {
      continue;
    }
    pf::Proposal& p = out[count++];
    p = partial_proposal(x, kDims, 0.02);  // the pelvis, m
    p.spread[model::kTorsoPitch] = config_.lean_proposal_spread_rad;
    if (config_.lean_keeps_hands) keep_hands(hands, last_pose, x, p);
  }
  return count;
}

void TrackingProposer::keep_hands(std::span<const Eigen::Vector3d> hands, const model::Pose& last,
                                  model::State& x, pf::Proposal& p) const {
  // Arms are angles in the torso's frame, so a leaning torso swings them with it; the hands stay
  // on the blobs they reach best, or where the last estimate had them.
  const model::ArmPair arms =
      model::reach_arm_pair(body_, hands, config_.hand_proposal_max_miss_m, x);
  if (arms.left < 0) model::reach(body_, model::Arm::kLeft, last.hand_centre_l, x);
  if (arms.right < 0) model::reach(body_, model::Arm::kRight, last.hand_centre_r, x);
  for (const model::Arm arm : {model::Arm::kLeft, model::Arm::kRight}) {
    for (const int k : model::arm_indices(arm)) redraw(x, k, config_.hand_proposal_spread_rad, p);
  }
}

int TrackingProposer::pair_and_turn_proposals(const model::State& last,
                                              const model::Pose& last_pose,
                                              std::span<const Eigen::Vector3d> hands,
                                              const Eigen::Vector3d& camera_W,
                                              std::span<pf::Proposal> out, int count) const {
  const double max_miss = config_.hand_proposal_max_miss_m;
  const int capacity = static_cast<int>(out.size());
  if (config_.pair_proposal && count < capacity) {
    model::State x = last;
    const model::ArmPair arms = model::reach_arm_pair(body_, hands, max_miss, x);
    // With one arm only, the hand proposals already hold the same move.
    if (arms.both()) {
      pf::Proposal& p = out[count++];
      p = partial_proposal(x, {}, 0.0);
      add_arms(x, arms, config_.hand_proposal_spread_rad, p);
    }
  }
  if (!config_.turn_proposals) return count;
  const double facing = model::BodyModel::facing_yaw(last_pose.joints[model::kHeadJoint], camera_W);
  const double off = std::remainder(last[model::kTorsoYaw] - facing, 2.0 * M_PI);
  if (std::abs(off) < config_.turn_proposal_min_rad) return count;
  constexpr std::array<int, 4> kTorsoDims{model::kTorsoX, model::kTorsoY, model::kTorsoZ,
                                          model::kTorsoYaw};
  const model::JointLimits& limits = body_.limits();
  // The mirror image of the yaw about the line of sight, then facing the camera.
  for (const double yaw : {facing - off, facing}) {
    if (count >= capacity) break;
    if (yaw < limits.min[model::kTorsoYaw] || yaw > limits.max[model::kTorsoYaw]) continue;
    model::State x = body_.turn_keeping_head(last, yaw);
    const model::ArmPair arms = model::reach_arm_pair(body_, hands, max_miss, x);
    pf::Proposal& p = out[count++];
    p = partial_proposal(x, kTorsoDims, 0.02);  // the pelvis, m
    p.spread[model::kTorsoYaw] = config_.turn_proposal_spread_rad;
    add_arms(x, arms, config_.hand_proposal_spread_rad, p);
  }
  return count;
}

}  // namespace hmc::pipeline
