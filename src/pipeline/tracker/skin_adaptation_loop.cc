#include "pipeline/tracker/skin_adaptation_loop.h"

namespace hmc::pipeline {

SkinAdaptationLoop::SkinAdaptationLoop(const cues::SkinModel& generic, const model::StereoRig& rig,
                                       const cues::SkinAdaptationConfig& config, int lag)
    : learner_(generic, config),
      rig_(rig),
      face_radius_m_(config.face_radius_m),
      lag_(lag),
      entries_(static_cast<std::size_t>(lag) + 1) {}

cues::SkinChroma SkinAdaptationLoop::update(uint64_t ordinal, pf::TrackStatus status,
                                            const model::BodyModel& body, const model::State& x,
                                            model::Pose& scratch,
                                            const cues::PreprocessedFrame& pre,
                                            const cues::Blobs3DMeasurement& blobs3d) {
  const bool tracking = status == pf::TrackStatus::kTracking;
  if (tracking) {
    // Only the face is needed: forward kinematics and one pinhole projection.
    body.pose(x, scratch);
    const Eigen::Vector3d head_C = pre.T_W_C.inverse() * scratch.face_skin;
    if (head_C.z() > 0.1) {
      const float radius_px = static_cast<float>(rig_.fx() * face_radius_m_ / head_C.z());
      // Without a block-matching map (cues.3d.body_depth off) the learner does not gate.
      learner_.learn(pre.left, rig_.project_left(head_C).cast<float>(), radius_px,
                     {&blobs3d.disparity, blobs3d.fx_baseline / head_C.z()});
    }
  } else if (status == pf::TrackStatus::kLost) {
    learner_.reset();
  }
  cues::SkinChroma chroma = learner_.chroma();
  if (!tracking) chroma.valid = false;
  std::lock_guard<std::mutex> lock(mutex_);
  Entry& e = entries_[ordinal % entries_.size()];
  e.ordinal = ordinal;
  e.chroma = chroma;
  return chroma;
}

cues::SkinChroma SkinAdaptationLoop::for_frame(uint64_t ordinal) const {
  if (ordinal < static_cast<uint64_t>(lag_)) return {};
  const uint64_t source = ordinal - static_cast<uint64_t>(lag_);
  std::lock_guard<std::mutex> lock(mutex_);
  const Entry& e = entries_[source % entries_.size()];
  return e.ordinal == source ? e.chroma : cues::SkinChroma{};
}

}  // namespace hmc::pipeline
