// Cue `sd`, 2D skin colour (paper IV-A.3). Per frame: skin probability of the processed left
// image by back-projecting the offline skin model (narrowed to the person's skin chroma while
// tracking, see skin_adaptation.h), skin blobs, then the skin distance image
//   I_SD(p) = min(truncate_px, d_blob(p) + centroid_weight * d_centroid(p))   (px)
// where d_blob is the distance to the nearest skin-blob pixel and d_centroid the distance to
// the nearest blob centroid, or with centroid_along_axis to the nearest blob's principal-axis
// segment (a point for a round blob). The centroid term breaks the tie inside a blob (d_blob is
// 0 all over a face), so a model head at the face centre scores better than one at its rim.
// Per particle: D = mean of I_SD at the projected head and hands (head only for the
// torso+head part mask), px; points outside the image count as the truncation, and a face
// turned away or a palm hidden behind the torso (model::CameraView) costs hidden_part_px, and a
// palm behind the scene (CameraView::hand_l_occluded, set by the likelihood) occluded_hand_px.
// Thread-safety: SkinPrepare is stateful (the adapted model, scratch) and runs on one thread at a
// time; skin_score is pure, thread-safe and allocation-free.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/config.h"
#include "cues/preprocess/preprocessed_frame.h"
#include "cues/skin/skin_adaptation.h"
#include "cues/skin/skin_blobs.h"
#include "cues/skin/skin_model.h"
#include "model/projector.h"

namespace hmc::cues {

struct SkinConfig {
  /// Standard deviation of D, px.
  double sigma = 6.0;
  /// Skin model file; relative paths are taken from the config directory by the caller.
  std::string skin_model = "skin/default.yaml";
  /// How skin pixels are grouped into blobs.
  SkinBlobConfig blobs;
  /// Weight of the distance to the blob centroid inside I_SD, unitless.
  double centroid_weight = 0.5;
  /// Measure d_centroid from a segment of each blob's principal axis, its long half-extent less
  /// its half-width either side of the centroid, rather than from the centroid point: a bare
  /// forearm and its hand make one long blob whose centroid is mid-forearm, and the point
  /// pulled the model palm 10-20 px back up the arm. A round face still gets a point, true/false.
  bool centroid_along_axis = true;
  /// I_SD truncation, px.
  double truncate_px = 40.0;
  /// What a face turned away, or a palm behind the torso or head, or either out of the image
  /// costs instead of I_SD at its projection (model::CameraView's visibility), px: no skin is
  /// to be expected there, so neither should the model be pulled onto skin elsewhere. Near the
  /// truncation, so that tucking a badly placed hand behind the torso is no escape (at 15 px a
  /// waving hand hid there).
  double hidden_part_px = 25.0;
  /// What a palm behind the scene (model::CameraView::hand_l_occluded, set while the track is
  /// locked from cue 3d's depth map, Blobs3DConfig::scene_occlusion) costs instead, px. The
  /// scene must show the occluder, so this is well under hidden_part_px; a palm whose
  /// projection is this near skin is never taken as occluded.
  double occluded_hand_px = 8.0;

  template <typename Archive>
  void serialize(Archive& a) {
    a("sigma", sigma, config::Range{0.01, 1000.0});
    a("skin_model", skin_model);
    a("blobs", blobs);
    a("centroid_weight", centroid_weight, config::Range{0.0, 10.0});
    a("centroid_along_axis", centroid_along_axis);
    a("truncate_px", truncate_px, config::Range{1.0, 1000.0});
    a("hidden_part_px", hidden_part_px, config::Range{0.0, 1000.0});
    a("occluded_hand_px", occluded_hand_px, config::Range{0.0, 1000.0});
  }
};

/// Measurement of cue `sd` for one frame.
struct SkinMeasurement {
  cv::Mat probability;  ///< CV_8UC1 skin probability 0..255
  cv::Mat mask;         ///< CV_8UC1 skin pixels that formed blobs
  SkinBlobs blobs;      ///< left-image skin blobs, largest first
  cv::Mat distance;     ///< I_SD, CV_32F, px
  float truncate_px = 40.0f;
  float hidden_part_px = 25.0f;
  float occluded_hand_px = 8.0f;
  bool valid = false;
};

class SkinPrepare {
 public:
  /// `model` must outlive the stage. `adapt` configures the per-person reweighting of the
  /// model (skin_adaptation.h), off until set_skin_chroma() hands it a learnt chroma.
  SkinPrepare(const SkinModel& model, const SkinConfig& config = {},
              const SkinAdaptationConfig& adapt = {});
  /// The person's skin chroma for the next frames (invalid: the generic model). Call on the
  /// stage's thread before process().
  void set_skin_chroma(const SkinChroma& chroma) { skin_.set_chroma(chroma); }
  bool adapted() const { return skin_.adapted(); }
  /// The whole stage: find_skin(), then measure(). Throws std::invalid_argument for bad input
  /// (see check_preprocessed).
  void process(const PreprocessedFrame& in, SkinMeasurement& out);
  /// Its first half: the left image's skin probability, skin mask and blobs, which cue 3d takes
  /// over when it would find the same ones (Blobs3DPrepare::process). Leaves `out` invalid until
  /// measure().
  void find_skin(const PreprocessedFrame& in, SkinMeasurement& out);
  /// Its second half: I_SD from find_skin()'s blobs in `out`.
  void measure(SkinMeasurement& out);
  const SkinConfig& config() const { return config_; }

 private:
  SkinConfig config_;
  AdaptiveSkinModel skin_;
  SkinBlobDetector detector_;
  cv::Mat inverted_;
  cv::Mat markers_;
  cv::Mat centroid_distance_;
};

/// D for cue `sd`, px.
float skin_score(const model::ModelView& view, const SkinMeasurement& m);

}  // namespace hmc::cues
