// Proposals while tracking: the moves the filter's random walk cannot make, drawn for a share of
// the particles (filter.tracking_proposal_share, pf::StepContext::tracking_proposals). Built from
// the last estimate and the frame's detections:
// - each arm reaching each hand blob (InitConfig::hand_proposals);
// - the torso leaning about the head (InitConfig::lean_proposals_rad);
// - both arms at once on the pair of hand blobs they reach best (InitConfig::pair_proposal);
// - the torso turned to the mirror image of its yaw about the line of sight, and turned to face
//   the camera, the head kept in place and both arms re-reaching the hand blobs
//   (InitConfig::turn_proposals). The last two are kinematic jumps between the look-alike
//   poses a silhouette and a short baseline cannot tell apart (after Sminchisescu and Triggs,
//   "Kinematic jump processes for monocular 3D human tracking", CVPR 2003).
// Units: metres in W, radians. Thread-safety: propose() is const and allocation-free; the
// class holds references only.
#pragma once

#include <Eigen/Core>
#include <span>
#include <tuple>

#include "cues/combined/cue_likelihood.h"
#include "model/body_model.h"
#include "pf/filters/likelihood.h"
#include "pipeline/tracker/tracker_config.h"

namespace hmc::pipeline {

class TrackingProposer {
 public:
  /// The most proposals propose() writes.
  static constexpr int kMaxProposals =
      2 * std::tuple_size_v<decltype(cues::Detections::hand_candidates_W)> +
      std::tuple_size_v<decltype(InitConfig::lean_proposals_rad)> + 3;

  /// `body` and `config` must outlive the proposer.
  TrackingProposer(const model::BodyModel& body, const InitConfig& config);

  /// Fills the front of `out` with the proposals around the last estimate `last`, given the
  /// frame's detections and the left camera's centre `camera_W`; returns how many (at most
  /// out.size()). Proposals redraw only the components they move (pf::Proposal::dims_mask).
  int propose(const model::State& last, const cues::Detections& detections,
              const Eigen::Vector3d& camera_W, std::span<pf::Proposal> out) const;

 private:
  // Each takes the last estimate `last`, its pose `last_pose` and the frame's hand blobs.
  int hand_proposals(const model::State& last, std::span<const Eigen::Vector3d> hands,
                     std::span<pf::Proposal> out, int count) const;
  int lean_proposals(const model::State& last, const model::Pose& last_pose,
                     std::span<const Eigen::Vector3d> hands, std::span<pf::Proposal> out,
                     int count) const;
  // Sets both arms of `x` onto the hand blobs, or else back to `last`'s hands, in `p`.
  void keep_hands(std::span<const Eigen::Vector3d> hands, const model::Pose& last, model::State& x,
                  pf::Proposal& p) const;
  int pair_and_turn_proposals(const model::State& last, const model::Pose& last_pose,
                              std::span<const Eigen::Vector3d> hands,
                              const Eigen::Vector3d& camera_W, std::span<pf::Proposal> out,
                              int count) const;

  const model::BodyModel& body_;
  const InitConfig& config_;
};

}  // namespace hmc::pipeline
