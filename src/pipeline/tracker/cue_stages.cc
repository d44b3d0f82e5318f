#include "pipeline/tracker/cue_stages.h"

namespace hmc::pipeline {

CueStages::CueStages(const TrackerConfig& config, const model::BodyModel& body,
                     const model::StereoRig& rig, const model::Projector& projector,
                     const std::filesystem::path& config_dir)
    : cue_set_(config.cues.cue_set()),
      size_(config.run.processing_width, config.run.processing_height),
      rig_(rig),
      silhouette_config_(config.cues.silhouette),
      preprocessor_(rig, config.cues.preprocess) {
  const bool run_blobs3d = cue_set_.has(cues::Cue::kBlobs3D) || config.init.use_detections;
  if (cue_set_.has(cues::Cue::kSkin) || run_blobs3d) {
    skin_model_ = std::make_unique<cues::SkinModel>(
        cues::SkinModel::load(cues::skin_model_path(config.cues, config_dir)));
  }
  if (cue_set_.has(cues::Cue::kEdges)) {
    edges_ = std::make_unique<cues::EdgePrepare>(config.cues.ed);
  }
  if (cue_set_.has(cues::Cue::kSkin)) {
    skin_ =
        std::make_unique<cues::SkinPrepare>(*skin_model_, config.cues.sd, config.cues.skin_adapt);
  }
  if (run_blobs3d) {
    blobs3d_ = std::make_unique<cues::Blobs3DPrepare>(*skin_model_, rig, config.cues.blobs3d,
                                                      config.cues.skin_adapt);
  }
  if (cue_set_.has(cues::Cue::kColour)) {
    colour_ = std::make_unique<cues::ColourPrepare>(config.cues.c);
  }
  if (run_blobs3d && config.monitor.enabled) {
    person_ = std::make_unique<cues::PersonDetector>(config.person);
  }
  likelihood_ = std::make_unique<cues::CueLikelihood>(body, projector, config.cues);
  // Both skin stages back-project the same left image with the same model and the same
  // per-frame chroma; with the same blob settings they find the same blobs.
  share_left_skin_ = skin_ && blobs3d_ && config.cues.sd.blobs == config.cues.blobs3d.blobs;
}

void CueStages::process_person(const cues::PreprocessedFrame& pre,
                               const cues::Blobs3DMeasurement& blobs3d,
                               cues::PersonMeasurement& person, cues::Silhouette& silhouette) {
  if (!person_ || blobs3d.disparity.empty()) {
    person.candidates.clear();
    person.depth.release();
    silhouette.valid = false;
    return;
  }
  person_->process(cues::person_input(blobs3d, rig_.fx(), rig_.fy(), rig_.cx(), rig_.cy(),
                                      rig_.calibration().floor, pre.T_W_C),
                   person);
  cues::silhouette_samples(person, silhouette_config_, silhouette);
}

cues::FrameMeasurements CueStages::measurements(const cues::PreprocessedFrame& pre,
                                                const cues::EdgeMeasurement& ed,
                                                const cues::SkinMeasurement& sd,
                                                const cues::Blobs3DMeasurement& blobs3d,
                                                const cues::ColourMeasurement* colour,
                                                const cues::Silhouette* silhouette) const {
  cues::FrameMeasurements m;
  m.ed = edges_ ? &ed : nullptr;
  m.sd = skin_ ? &sd : nullptr;
  m.blobs3d = blobs3d_ ? &blobs3d : nullptr;
  m.c = colour_ ? colour : nullptr;
  m.silhouette = person_ ? silhouette : nullptr;
  m.T_W_C = pre.T_W_C;
  return m;
}

void CueStages::allocate(CueFrame& frame) const { frame.pre.allocate(size_); }

void CueStages::process_serial(const StereoFrame& raw, CueFrame& f) {
  preprocessor_.process_metadata(raw, f.pre);
  preprocessor_.process_camera(0, raw, f.pre);
  preprocessor_.process_camera(1, raw, f.pre);
  if (edges_) edges_->process(f.pre, f.ed);
  if (skin_) skin_->process(f.pre, f.sd);
  if (blobs3d_) {
    blobs3d_->process(f.pre, f.blobs3d, shared_left_skin(f.sd));
    process_person(f.pre, f.blobs3d, f.person, f.silhouette);
  }
  if (colour_) colour_->process(f.pre, f.colour);
  likelihood_->set_frame(measurements(f.pre, f.ed, f.sd, f.blobs3d, &f.colour, &f.silhouette));
}

}  // namespace hmc::pipeline
