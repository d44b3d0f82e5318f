// The proposal stage, between the person stage and the filter: the candidate states the filter
// draws a share of its particles from on this frame (pf::StepContext). While the filter is not
// tracking, the neutral posture under each detected head blob (InitConfig::use_detections) and
// under each person region's face (TrackMonitorConfig::max_person_proposals); while tracking,
// the partial moves around the last estimate (TrackingProposer). Units: metres in W, radians.
// Thread-safety: thread-compatible; process() is const and allocation-free, the stage holds
// references to the body model and the configs only.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <span>

#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/combined/cue_likelihood.h"
#include "cues/person/person_detector.h"
#include "model/body_model.h"
#include "pf/core/track_status.h"
#include "pf/filters/likelihood.h"
#include "pipeline/tracker/track_monitor.h"
#include "pipeline/tracker/tracker_config.h"
#include "pipeline/tracker/tracking_proposals.h"

namespace hmc::pipeline {

/// What one frame's proposals are made from. The pointers are not owned.
struct ProposalInput {
  /// The filter's status before this frame's step: which kind of proposals it will use.
  pf::TrackStatus status = pf::TrackStatus::kSearching;
  /// The filter's last estimate, which the tracking proposals move from.
  model::State last = model::State::Zero();
  /// The frame's detections (CueLikelihood::detections()); required.
  const cues::Detections* detections = nullptr;
  /// The person stage's regions (CueStages::process_person); null: none.
  const cues::PersonMeasurement* person = nullptr;
  /// Rectified left camera -> W of the frame.
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();
};

/// One frame's proposals (caller-owned, reused every frame).
struct ProposalSet {
  /// Whole-body candidates for a searching or lost filter (pf::StepContext::proposals).
  std::array<pf::Proposal, cues::Blobs3DMeasurement::kMaxPoints> head{};
  int head_count = 0;
  /// Partial candidates for a tracking filter (pf::StepContext::tracking_proposals).
  std::array<pf::Proposal, TrackingProposer::kMaxProposals> tracking{};
  int tracking_count = 0;

  std::span<const pf::Proposal> heads() const {
    return {head.data(), static_cast<std::size_t>(head_count)};
  }
  std::span<const pf::Proposal> tracking_moves() const {
    return {tracking.data(), static_cast<std::size_t>(tracking_count)};
  }
};

class ProposalStage {
 public:
  /// `body` and `config` must outlive the stage.
  ProposalStage(const model::BodyModel& body, const TrackerConfig& config);

  /// Fills `out` with the proposals for `in`: head proposals unless tracking, tracking
  /// proposals while tracking; the other kind is left empty.
  void process(const ProposalInput& in, ProposalSet& out) const;

  /// The neutral posture with its face skin at `face_W` (a triangulated head blob), W.
  pf::Proposal head_proposal(const Eigen::Vector3d& face_W) const;

 private:
  const model::BodyModel& body_;
  const InitConfig& init_;
  const TrackMonitorConfig& monitor_;
  TrackingProposer tracking_;
  Eigen::Vector3d face_to_pelvis_B_ = Eigen::Vector3d::Zero();  ///< neutral posture, m
};

}  // namespace hmc::pipeline
