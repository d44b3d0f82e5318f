// The tracker's per-person skin adaptation (cues/skin/skin_adaptation.h) in frame order: after
// frame o's filter step the person's skin chroma is learnt from the tracked face (forgotten once
// the track is lost), and frame o + lag's prepare stages use it. Frame o is admitted only once
// fewer than `lag` (run.max_in_flight) frames are inside and frames leave in order, so the
// filter step of frame o - lag has always finished when o's prepare stages run: using exactly
// that frame's chroma makes the result independent of thread timing. hmc-oracle replays the
// same loop from a run's poses.
// Thread-safety: update() is called by one thread at a time, in frame order; for_frame() may be
// called from any thread. Nothing allocates after construction.
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/preprocess/preprocessed_frame.h"
#include "cues/skin/skin_adaptation.h"
#include "model/body_model.h"
#include "model/stereo_rig.h"
#include "pf/core/estimate.h"

namespace hmc::pipeline {

class SkinAdaptationLoop {
 public:
  /// `generic` and `rig` must outlive the loop; `lag` >= 1 frames.
  SkinAdaptationLoop(const cues::SkinModel& generic, const model::StereoRig& rig,
                     const cues::SkinAdaptationConfig& config, int lag);

  /// After frame `ordinal`'s filter step with track `status` and estimate `x` (posed into
  /// `scratch` while tracking): learns from the face around the estimate's head in `pre`'s left
  /// image (gated by `blobs3d`'s disparity map when it has one) while tracking, forgets the
  /// person when lost, and publishes the chroma frame ordinal + lag uses (invalid unless
  /// tracking), which it returns.
  cues::SkinChroma update(uint64_t ordinal, pf::TrackStatus status, const model::BodyModel& body,
                          const model::State& x, model::Pose& scratch,
                          const cues::PreprocessedFrame& pre,
                          const cues::Blobs3DMeasurement& blobs3d);

  /// The chroma frame `ordinal`'s prepare stages use: invalid for the first `lag` frames, and
  /// for a frame whose source frame's update was skipped (a failed filter step).
  cues::SkinChroma for_frame(uint64_t ordinal) const;

 private:
  struct Entry {
    uint64_t ordinal = ~uint64_t{0};
    cues::SkinChroma chroma;
  };
  cues::SkinChromaLearner learner_;
  const model::StereoRig& rig_;
  double face_radius_m_;
  const int lag_;
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
};

}  // namespace hmc::pipeline
