#include "pipeline/tracker/appearance_stage.h"

namespace hmc::pipeline {

AppearanceStage::AppearanceStage(const model::BodyModel& body, const model::Projector& projector,
                                 const model::StereoRig& rig, cues::ColourPrepare* colour,
                                 const cues::SkinModel* generic_skin,
                                 const cues::SkinAdaptationConfig& skin_config, int lag)
    : body_(body), projector_(projector), colour_(colour) {
  if (colour_ != nullptr) view_ = std::make_unique<model::ModelView>();
  if (skin_config.enabled && generic_skin != nullptr) {
    skin_ = std::make_unique<SkinAdaptationLoop>(*generic_skin, rig, skin_config, lag);
  }
}

void AppearanceStage::process(const AppearanceInput& in, AppearanceUpdate& out) {
  out = AppearanceUpdate{};
  if (colour_ != nullptr) {
    if (in.status == pf::TrackStatus::kTracking && !colour_->has_reference()) {
      body_.pose(in.state, pose_);
      projector_.project(pose_, in.pre->T_W_C, model::PartMask::kFullBody, *view_);
      colour_->learn_reference(*view_, *in.colour);
      out.colour_learnt = true;
    } else if (in.status == pf::TrackStatus::kLost && colour_->has_reference()) {
      colour_->clear_reference();
      out.colour_forgotten = true;
    }
  }
  if (skin_) {
    out.skin = skin_->update(in.ordinal, in.status, body_, in.state, pose_, *in.pre, *in.blobs3d);
  }
}

cues::SkinChroma AppearanceStage::skin_for_frame(uint64_t ordinal) const {
  return skin_ ? skin_->for_frame(ordinal) : cues::SkinChroma{};
}

}  // namespace hmc::pipeline
