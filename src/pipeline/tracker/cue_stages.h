// The tracker's per-frame cue stages and the likelihood over them, built from the config in
// one place so that the tracker and the offline diagnostics (pipeline/eval/oracle.h) score a
// frame with exactly the same cues.
//
// Thread-safety: as the stages it holds (cues/*): each prepare stage is serial, the likelihood
// is evaluated concurrently between set_frame() calls. process_serial() runs every stage of one
// frame on the calling thread, for tools that replay a recording without the flow graph.
#pragma once

#include <filesystem>
#include <memory>

#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/colour/colour_cue.h"
#include "cues/combined/cue_likelihood.h"
#include "cues/edges/edge_cue.h"
#include "cues/person/person_detector.h"
#include "cues/person/silhouette.h"
#include "cues/preprocess/preprocessor.h"
#include "cues/skin/skin_cue.h"
#include "cues/skin/skin_model.h"
#include "model/body_model.h"
#include "model/projector.h"
#include "model/stereo_rig.h"
#include "pipeline/tracker/tracker_config.h"

namespace hmc::pipeline {

/// One frame's cue buffers (what FrameSlot holds in the tracker), for serial use.
struct CueFrame {
  cues::PreprocessedFrame pre;
  cues::EdgeMeasurement ed;
  cues::SkinMeasurement sd;
  cues::Blobs3DMeasurement blobs3d;
  cues::ColourMeasurement colour;
  cues::PersonMeasurement person;
  cues::Silhouette silhouette;  ///< of `person`'s best region
};

class CueStages {
 public:
  /// `body`, `rig` and `projector` must outlive the stages. Relative paths in the config (the
  /// skin model) are taken from `config_dir`. Throws like the stages' constructors (missing
  /// skin model, bad cue list).
  CueStages(const TrackerConfig& config, const model::BodyModel& body, const model::StereoRig& rig,
            const model::Projector& projector, const std::filesystem::path& config_dir);

  const cues::CueSet& cue_set() const { return cue_set_; }

  cues::Preprocessor& preprocessor() { return preprocessor_; }
  /// Null when the cue is off (blobs3d also runs for detections, InitConfig::use_detections).
  cues::EdgePrepare* edges() { return edges_.get(); }
  cues::SkinPrepare* skin() { return skin_.get(); }
  cues::Blobs3DPrepare* blobs3d() { return blobs3d_.get(); }
  cues::ColourPrepare* colour() { return colour_.get(); }
  /// Null unless the person stage runs: monitor.enabled with cue 3d's stage.
  cues::PersonDetector* person() { return person_.get(); }
  /// What cue 3d takes over of cue sd's measurement `sd` (its left skin, see
  /// Blobs3DPrepare::process): `&sd` when both run with the same blob settings, so that they
  /// would find the same skin; otherwise null.
  const cues::SkinMeasurement* shared_left_skin(const cues::SkinMeasurement& sd) const {
    return share_left_skin_ ? &sd : nullptr;
  }
  /// The generic skin model, null when neither skin cue runs.
  const cues::SkinModel* skin_model() const { return skin_model_.get(); }
  cues::CueLikelihood& likelihood() { return *likelihood_; }
  const cues::CueLikelihood& likelihood() const { return *likelihood_; }

  /// The person stage: the person regions on cue 3d's disparity map (the rig's floor when it
  /// has one) and the best region's silhouette samples; clears both when the stage is off or
  /// the map is empty.
  void process_person(const cues::PreprocessedFrame& pre, const cues::Blobs3DMeasurement& blobs3d,
                      cues::PersonMeasurement& person, cues::Silhouette& silhouette);

  /// The measurements of the enabled stages, for CueLikelihood::set_frame().
  cues::FrameMeasurements measurements(const cues::PreprocessedFrame& pre,
                                       const cues::EdgeMeasurement& ed,
                                       const cues::SkinMeasurement& sd,
                                       const cues::Blobs3DMeasurement& blobs3d,
                                       const cues::ColourMeasurement* colour,
                                       const cues::Silhouette* silhouette) const;

  /// Sizes `frame` for the processing resolution.
  void allocate(CueFrame& frame) const;
  /// Preprocesses `raw` and runs every enabled prepare stage (colour included when on) on the
  /// calling thread, then points the likelihood at the result. `frame` must stay unchanged
  /// while the likelihood is evaluated.
  void process_serial(const StereoFrame& raw, CueFrame& frame);

 private:
  cues::CueSet cue_set_;
  cv::Size size_;
  const model::StereoRig& rig_;
  cues::SilhouetteConfig silhouette_config_;
  cues::Preprocessor preprocessor_;
  std::unique_ptr<cues::SkinModel> skin_model_;
  std::unique_ptr<cues::EdgePrepare> edges_;
  std::unique_ptr<cues::SkinPrepare> skin_;
  std::unique_ptr<cues::Blobs3DPrepare> blobs3d_;
  std::unique_ptr<cues::ColourPrepare> colour_;
  std::unique_ptr<cues::PersonDetector> person_;
  std::unique_ptr<cues::CueLikelihood> likelihood_;
  bool share_left_skin_ = false;
};

}  // namespace hmc::pipeline
