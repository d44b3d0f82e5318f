// The appearance-learning stage, after the filter: what the cue stages learn about the tracked
// person from the frame's estimate. The colour cue's reference (cues/colour/colour_cue.h) is
// learnt on the first tracking frame and forgotten once the track is lost; the person's skin
// chroma (SkinAdaptationLoop) is learnt from the tracked face on every tracking frame, forgotten
// once lost, and left to the generic model whenever the track is not locked.
// Who sees the update (the graph's one back edge, tracker.cc): the colour cue of the next frame,
// which runs only after this stage finished; the skin stages of frame ordinal + lag
// (run.max_in_flight), which the frame gate admits only after this frame finished.
// Thread-safety: process() one frame at a time, in frame order; skin_for_frame() from any thread.
#pragma once

#include <cstdint>
#include <memory>

#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/colour/colour_cue.h"
#include "cues/preprocess/preprocessed_frame.h"
#include "cues/skin/skin_adaptation.h"
#include "cues/skin/skin_model.h"
#include "model/body_model.h"
#include "model/projector.h"
#include "model/stereo_rig.h"
#include "pf/core/track_status.h"
#include "pipeline/tracker/skin_adaptation_loop.h"

namespace hmc::pipeline {

/// One frame's estimate and the measurements it was made on. The pointers are not owned.
struct AppearanceInput {
  /// The frame's admission ordinal (FrameGate), which keys the skin chroma's lag.
  uint64_t ordinal = 0;
  /// The estimate's final status (after the track monitor) and state.
  pf::TrackStatus status = pf::TrackStatus::kSearching;
  model::State state = model::State::Zero();
  const cues::PreprocessedFrame* pre = nullptr;       ///< required with skin adaptation
  const cues::Blobs3DMeasurement* blobs3d = nullptr;  ///< required with skin adaptation
  const cues::ColourMeasurement* colour = nullptr;    ///< required with the colour cue
};

/// What one frame changed (caller-owned).
struct AppearanceUpdate {
  bool colour_learnt = false;     ///< the colour reference was learnt on this frame
  bool colour_forgotten = false;  ///< the colour reference was cleared on this frame
  /// The chroma the skin stages of frame ordinal + lag use (invalid unless tracking, or without
  /// skin adaptation).
  cues::SkinChroma skin;
};

class AppearanceStage {
 public:
  /// `colour` (the colour cue's stage, null when the cue is off) and `body`, `projector`, `rig`
  /// and `generic_skin` must outlive the stage. The skin is adapted when `skin_config.enabled`
  /// and there is a generic model, with `lag` (>= 1) frames between update and use.
  AppearanceStage(const model::BodyModel& body, const model::Projector& projector,
                  const model::StereoRig& rig, cues::ColourPrepare* colour,
                  const cues::SkinModel* generic_skin,
                  const cues::SkinAdaptationConfig& skin_config, int lag);

  void process(const AppearanceInput& in, AppearanceUpdate& out);

  /// Whether the skin stages take their chroma from skin_for_frame().
  bool adapts_skin() const { return skin_ != nullptr; }
  /// The chroma frame `ordinal`'s skin stages use (SkinAdaptationLoop::for_frame); invalid
  /// without skin adaptation.
  cues::SkinChroma skin_for_frame(uint64_t ordinal) const;

 private:
  const model::BodyModel& body_;
  const model::Projector& projector_;
  cues::ColourPrepare* colour_;
  std::unique_ptr<SkinAdaptationLoop> skin_;
  model::Pose pose_;
  std::unique_ptr<model::ModelView> view_;  ///< for the colour reference only
};

}  // namespace hmc::pipeline
