// The combined likelihood of the enabled cues (paper IV-A, eq. for p(z|x)): cues are
// independent given the state, so log p(z | x) = - sum over present cues of D_cue^2 /
// (2 sigma_cue^2), plus cue 3d's body-depth term D_depth^2 / (2 body_depth_sigma_m^2) (see
// blobs3d_cue.h) when FrameMeasurements::locked is set. While locked, a palm behind something
// the block-matching map sees nearer than the person (a table) is marked occluded for cues sd
// and 3d (Blobs3DConfig::scene_occlusion). A cue with nothing to say this
// frame (no 3D blob, no colour reference) contributes nothing. evaluate_view() has no pose, so
// it leaves the body-depth term out.
//
// Use: the per-frame stages (EdgePrepare, SkinPrepare, Blobs3DPrepare, ColourPrepare) fill
// their measurements; then set_frame() points the likelihood at them, then the filter calls
// log_likelihood() from any number of threads. set_frame() must not run concurrently with
// log_likelihood(), and the measurements must stay unchanged until the next set_frame().
//
// Thread-safety and allocation: log_likelihood() is const, pure in x and allocation-free. Its
// scratch (the Pose and the ModelView, ~11 kB) lives on the calling thread's stack, which is
// per-thread scratch without the index bookkeeping or false sharing of a shared array.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>

#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/colour/colour_cue.h"
#include "cues/combined/cues_config.h"
#include "cues/edges/edge_cue.h"
#include "cues/likelihood.h"
#include "cues/person/silhouette.h"
#include "cues/skin/skin_cue.h"
#include "model/body_model.h"
#include "model/projector.h"

namespace hmc::cues {

/// How the pipeline asks a frame to be scored: for a search over far-off hypotheses, or for a
/// locked track's neighbourhood (TrackStatus::kTracking). The likelihood keeps no track state.
enum class ScoringMode { kSearch, kTrack };

/// The current frame's measurements. Pointers are not owned; null for a cue not computed.
struct FrameMeasurements {
  const EdgeMeasurement* ed = nullptr;
  const SkinMeasurement* sd = nullptr;
  const Blobs3DMeasurement* blobs3d = nullptr;
  const ColourMeasurement* c = nullptr;
  /// Rectified left camera -> W at the frame's pan/tilt (PreprocessedFrame::T_W_C).
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();
  /// kTrack: cue 3d also scores the blobs no model hand explains and keeps the hands apart
  /// (Blobs3DConfig::explain_blobs, exclusive_hands, static_hands_while_locked); the far-off
  /// particles of a search are not what those terms are for. The body depth
  /// (Blobs3DConfig::body_depth) and the silhouette are scored in both modes: they need no skin
  /// colour, and keep the search off skin-coloured walls (docs/experiments.md).
  ScoringMode mode = ScoringMode::kTrack;
  /// The person region's silhouette (CuesConfig::silhouette); null or invalid: no term.
  const Silhouette* silhouette = nullptr;
};

/// Per-cue distances of one evaluation, for diagnostics and tests.
struct CueTerms {
  std::array<float, kCueCount> distance{};  ///< D per cue, in the cue's unit
  std::array<bool, kCueCount> present{};    ///< whether the cue contributed
  float body_depth_m = 0.0f;                ///< cue 3d's body-depth distance, m
  bool body_depth_present = false;          ///< whether the body-depth term contributed
  float silhouette_m = 0.0f;                ///< the silhouette distance D, m (silhouette.h)
  bool silhouette_present = false;          ///< whether the silhouette term contributed
  float pelvis_below_floor_bound_m = 0.0f;  ///< shortfall under the floor prior's bound, m
  double log_likelihood = 0.0;
};

/// Detections usable as (re-)initialisation proposals by the filters, in W, m.
struct Detections {
  std::optional<Eigen::Vector3d> head_W;  ///< triangulated head blob (face-labelled if possible)
  /// Head candidates (head_W first, then other head-sized blobs by decreasing metric area), m.
  std::array<Eigen::Vector3d, Blobs3DMeasurement::kMaxPoints> head_candidates_W{};
  int head_candidate_count = 0;  ///< valid entries of head_candidates_W
  std::array<Eigen::Vector3d, 2> hands_W{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  int hand_count = 0;  ///< valid entries of hands_W (unlabelled left/right)
  /// The hand points (Blob3D::hand_point) of every blob of plausible hand size other than the head
  /// blob (unlabelled), W, m.
  std::array<Eigen::Vector3d, 2 * Blobs3DMeasurement::kMaxPoints> hand_candidates_W{};
  int hand_candidate_count = 0;  ///< valid entries of hand_candidates_W
  Faces faces;                   ///< face boxes in the processed left image, px
};

class CueLikelihood final : public Likelihood {
 public:
  /// `model` and `projector` must outlive the likelihood. Throws config::ConfigError for a
  /// bad cue list.
  CueLikelihood(const model::BodyModel& model, const model::Projector& projector,
                const CuesConfig& config);

  /// Points at this frame's measurements. Throws std::invalid_argument naming the cue when an
  /// enabled cue has no measurement.
  void set_frame(const FrameMeasurements& frame);

  double log_likelihood(const model::State& x, model::PartMask mask) const override;
  /// Same, also reporting per-cue distances when `terms` is not null.
  double evaluate(const model::State& x, model::PartMask mask, CueTerms* terms) const;
  /// The cue sum for an already projected model view (mask taken from the view).
  double evaluate_view(const model::ModelView& view, CueTerms* terms) const;

  /// Detections of the current frame (empty when cue 3d was not computed).
  Detections detections() const;

  const CueSet& cue_set() const { return cues_; }
  /// Enables or disables cues at run time (e.g. `--cues`); not concurrently with evaluation.
  void set_cue_set(const CueSet& cues) { cues_ = cues; }

 private:
  /// Sets the left camera's hand_l_occluded / hand_r_occluded of `view` (Blobs3DConfig::
  /// scene_occlusion): a visible palm not on skin whose surroundings the block-matching map
  /// sees nearer than both the palm and the person's front.
  void mark_scene_occlusion(const model::Pose& pose, model::ModelView& view) const;

  const model::BodyModel& model_;
  const model::Projector& projector_;
  CueSet cues_;
  std::array<double, kCueCount> inv_two_sigma2_{};
  double depth_inv_two_sigma2_ = 0.0;
  double depth_truncate_m_ = 0.3;
  bool silhouette_ = false;
  double silhouette_inv_two_sigma2_ = 0.0;
  double silhouette_truncate_m_ = 0.3;
  bool explain_blobs_ = false;
  bool exclusive_hands_ = false;
  bool static_hands_ = false;
  bool scene_occlusion_ = false;
  double occlusion_margin_m_ = 0.2;
  double torso_half_depth_m_ = 0.1;
  std::optional<model::FloorPlane> floor_;  ///< the rig's, when it has one and the prior is on
  double min_pelvis_height_m_ = 0.0;
  double floor_inv_two_sigma2_ = 0.0;
  FrameMeasurements frame_;
  Eigen::Isometry3d T_C_W_ = Eigen::Isometry3d::Identity();  ///< frame_.T_W_C inverted once
};

}  // namespace hmc::cues
