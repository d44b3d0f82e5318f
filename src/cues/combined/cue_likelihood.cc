#include "cues/combined/cue_likelihood.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "cues/preprocess/sample.h"

namespace hmc::cues {

CueLikelihood::CueLikelihood(const model::BodyModel& model, const model::Projector& projector,
                             const CuesConfig& config)
    : model_(model), projector_(projector) {
  config.validate();
  cues_ = config.cue_set();
  const std::array<double, kCueCount> sigma{config.ed.sigma, config.sd.sigma, config.blobs3d.sigma,
                                            config.c.sigma};
  for (int i = 0; i < kCueCount; ++i) inv_two_sigma2_[i] = 1.0 / (2.0 * sigma[i] * sigma[i]);
  const double depth_sigma = config.blobs3d.body_depth_sigma_m;
  depth_inv_two_sigma2_ = 1.0 / (2.0 * depth_sigma * depth_sigma);
  depth_truncate_m_ = config.blobs3d.body_depth_truncate_m;
  silhouette_ = config.silhouette.enabled;
  silhouette_inv_two_sigma2_ = 1.0 / (2.0 * config.silhouette.sigma_m * config.silhouette.sigma_m);
  silhouette_truncate_m_ = config.silhouette.truncate_m;
  explain_blobs_ = config.blobs3d.explain_blobs && config.blobs3d.hand_nearest_candidate;
  exclusive_hands_ = config.blobs3d.exclusive_hands && config.blobs3d.hand_nearest_candidate;
  static_hands_ = config.blobs3d.static_hands_while_locked && config.blobs3d.hand_nearest_candidate;
  scene_occlusion_ = config.blobs3d.scene_occlusion;
  occlusion_margin_m_ = config.blobs3d.occlusion_margin_m;
  const model::BodyShape& shape = model.config().shape;
  torso_half_depth_m_ = shape.torso_bottom_half_width * shape.torso_depth_ratio;
  if (config.floor.min_pelvis_height_m > 0.0) floor_ = projector.rig().calibration().floor;
  min_pelvis_height_m_ = config.floor.min_pelvis_height_m;
  floor_inv_two_sigma2_ = 1.0 / (2.0 * config.floor.sigma_m * config.floor.sigma_m);
}

void CueLikelihood::set_frame(const FrameMeasurements& frame) {
  const auto need = [&](Cue c, const void* m) {
    if (cues_.has(c) && m == nullptr) {
      throw std::invalid_argument("CueLikelihood: cue '" +
                                  std::string(kCueNames[static_cast<int>(c)]) +
                                  "' is enabled but the frame has no measurement for it; run "
                                  "its prepare stage or remove it from --cues");
    }
  };
  need(Cue::kEdges, frame.ed);
  need(Cue::kSkin, frame.sd);
  need(Cue::kBlobs3D, frame.blobs3d);
  need(Cue::kColour, frame.c);
  frame_ = frame;
  T_C_W_ = frame.T_W_C.inverse();
}

double CueLikelihood::log_likelihood(const model::State& x, model::PartMask mask) const {
  return evaluate(x, mask, nullptr);
}

double CueLikelihood::evaluate(const model::State& x, model::PartMask mask, CueTerms* terms) const {
  model::Pose pose;
  model_.pose(x, pose);
  model::ModelView view;
  projector_.project(pose, frame_.T_W_C, mask, view);
  // The body's depth against the stereo surface while searching as well as tracking: it needs
  // no skin colour, and the search otherwise follows skin-coloured walls.
  const bool depth =
      cues_.has(Cue::kBlobs3D) && frame_.blobs3d && !frame_.blobs3d->disparity.empty();
  if (depth && scene_occlusion_ && mask == model::PartMask::kFullBody) {
    mark_scene_occlusion(pose, view);
  }
  double log_p = evaluate_view(view, terms);
  if (floor_) {
    const double shortfall =
        min_pelvis_height_m_ - floor_->height_of(pose.joints[model::kTorsoJoint]);
    if (shortfall > 0.0) log_p -= shortfall * shortfall * floor_inv_two_sigma2_;
    if (terms) terms->pelvis_below_floor_bound_m = static_cast<float>(std::max(shortfall, 0.0));
  }
  const bool silhouette = silhouette_ && frame_.silhouette != nullptr && frame_.silhouette->valid;
  if (depth || silhouette) {
    SegmentAxes axes;
    segment_axes(model_, pose, T_C_W_, mask, axes);
    if (depth) {
      const std::optional<float> d =
          body_depth_score(axes, projector_.rig(), *frame_.blobs3d, depth_truncate_m_);
      if (d) log_p -= static_cast<double>(*d) * *d * depth_inv_two_sigma2_;
      if (terms) {
        terms->body_depth_present = d.has_value();
        terms->body_depth_m = d.value_or(0.0f);
      }
    }
    if (silhouette) {
      const std::optional<float> d = silhouette_score(
          axes, *frame_.silhouette, mask == model::PartMask::kFullBody, silhouette_truncate_m_);
      if (d) log_p -= static_cast<double>(*d) * *d * silhouette_inv_two_sigma2_;
      if (terms) {
        terms->silhouette_present = d.has_value();
        terms->silhouette_m = d.value_or(0.0f);
      }
    }
  }
  if (terms) terms->log_likelihood = log_p;
  return log_p;
}

void CueLikelihood::mark_scene_occlusion(const model::Pose& pose, model::ModelView& view) const {
  model::CameraView& cam = view.cameras[0];
  // A palm whose projection lies on skin shows itself whatever the map says there: stereo
  // noise on a striped shirt must not hide a hand resting in view.
  const SkinMeasurement* sd =
      cues_.has(Cue::kSkin) && frame_.sd && frame_.sd->valid ? frame_.sd : nullptr;
  const auto may_be_occluded = [&](bool visible, const Eigen::Vector2f& px) {
    return visible && !(sd && sample_nearest(sd->distance, px.x(), px.y(), sd->truncate_px) <=
                                  sd->occluded_hand_px);
  };
  const bool check_l = may_be_occluded(cam.hand_l_visible, cam.hand_l);
  const bool check_r = may_be_occluded(cam.hand_r_visible, cam.hand_r);
  if (!check_l && !check_r) return;
  const model::StereoRig& rig = projector_.rig();
  // The person's front: the nearest of the model's shoulders and pelvis less the torso's half
  // depth, and the map's median depth under the model torso, so that neither a model pushed
  // back in depth nor the person's own body is taken for the occluder.
  const Eigen::Vector3d pelvis_C = T_C_W_ * pose.joints[model::kTorsoJoint];
  const Eigen::Vector3d shoulder_l_C = T_C_W_ * pose.joints[model::kShoulderL];
  const Eigen::Vector3d shoulder_r_C = T_C_W_ * pose.joints[model::kShoulderR];
  double front_z =
      std::min({pelvis_C.z(), shoulder_l_C.z(), shoulder_r_C.z()}) - torso_half_depth_m_;
  const Eigen::Vector3d chest_C = 0.5 * (shoulder_l_C + shoulder_r_C);
  if (const auto measured = measured_depth_along(pelvis_C, chest_C, rig, *frame_.blobs3d)) {
    front_z = std::min(front_z, *measured);
  }
  const auto behind = [&](const Eigen::Vector3d& hand_W) {
    return behind_scene(T_C_W_ * hand_W, front_z, rig, *frame_.blobs3d, occlusion_margin_m_);
  };
  cam.hand_l_occluded = check_l && behind(view.hand_l_W);
  cam.hand_r_occluded = check_r && behind(view.hand_r_W);
}

double CueLikelihood::evaluate_view(const model::ModelView& view, CueTerms* terms) const {
  std::array<std::optional<float>, kCueCount> d{};
  if (cues_.has(Cue::kEdges) && frame_.ed && frame_.ed->valid) d[0] = edge_score(view, *frame_.ed);
  if (cues_.has(Cue::kSkin) && frame_.sd && frame_.sd->valid) d[1] = skin_score(view, *frame_.sd);
  if (cues_.has(Cue::kBlobs3D) && frame_.blobs3d) {
    const bool track = frame_.mode == ScoringMode::kTrack;
    d[2] = blobs3d_score(view, *frame_.blobs3d, explain_blobs_ && track, exclusive_hands_ && track,
                         static_hands_ && track);
  }
  if (cues_.has(Cue::kColour) && frame_.c) d[3] = colour_score(view, *frame_.c);
  double log_p = 0.0;
  for (int i = 0; i < kCueCount; ++i) {
    if (d[i]) log_p -= static_cast<double>(*d[i]) * *d[i] * inv_two_sigma2_[i];
  }
  if (terms) {
    for (int i = 0; i < kCueCount; ++i) {
      terms->present[i] = d[i].has_value();
      terms->distance[i] = d[i].value_or(0.0f);
    }
    terms->log_likelihood = log_p;
  }
  return log_p;
}

Detections CueLikelihood::detections() const {
  Detections out;
  const Blobs3DMeasurement* m = frame_.blobs3d;
  if (m == nullptr || !m->valid) return out;
  out.faces = m->faces;
  if (m->head >= 0) {
    out.head_W = m->head_W;
    out.head_candidates_W = m->head_candidates_W;
    out.head_candidate_count = m->head_candidate_count;
  }
  for (const int h : m->hands) {
    if (h >= 0) out.hands_W[out.hand_count++] = m->points[h].p_W;
  }
  for (int i = 0; i < m->hand_candidate_count; ++i) {
    const int k = m->hand_candidates[i];
    const Blob3D& blob = m->points[k];
    // The head blob is a hand candidate only when a hand joins it (either end may hold it).
    if (k == m->head && !m->holds_hand(blob)) continue;
    for (int e = 0; e < blob.hand_point_count(); ++e)
      out.hand_candidates_W[out.hand_candidate_count++] = blob.hand_point(e);
  }
  if (m->hand_candidate_count == 0) {
    // Without hand_nearest_candidate the labelled hands are the candidates.
    for (int i = 0; i < out.hand_count; ++i)
      out.hand_candidates_W[out.hand_candidate_count++] = out.hands_W[i];
  }
  return out;
}

}  // namespace hmc::cues
