// Per-person adaptive skin colour. The generic skin model (a published skin locus) is wide
// enough for every skin tone, so in a cluttered room it also accepts wood, beige walls and
// white shirt stripes, and the hands merge with clutter or lose their blob. Once the track is
// locked, the person's own skin chroma is learnt from the face (the pixels around the tracked
// head centre that the generic model accepts) as a Gaussian in normalised rg, updated slowly,
// and the generic model is reweighted by it:
//   P'(skin | c) = P(skin | c) * max(weight_floor, exp(-d^2 / (2 width_sd^2)))
// with d the Mahalanobis distance of c from the learnt mean. Without a learnt chroma (not
// tracking) the generic model is used unchanged. The reweighted model is tabulated at a finer
// resolution than the generic one, since a person's skin and wood differ by ~0.02 in g, less
// than one generic bin.
//
// Roles: SkinChromaLearner runs where the track state is known (the tracker's filter step,
// serial in frame order); each prepare stage owns an AdaptiveSkinModel and is handed the
// chroma to use for its frame (set_chroma), so the result depends only on the frame order.
// Thread-safety: both classes are used by one thread at a time; nothing allocates after
// construction.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/config.h"
#include "cues/skin/skin_model.h"

namespace hmc::cues {

struct SkinAdaptationConfig {
  /// Learn the person's skin chroma while tracking and reweight the skin model by it.
  bool enabled = true;
  /// Weight of one frame's face chroma in the running estimate, fraction per frame. Slow, so
  /// one frame whose head estimate is off the face cannot pull the model onto clutter.
  double learn_rate = 0.1;
  /// Radius of the disc around the projected head centre whose pixels are learnt, m (the
  /// inner face; hair and background at the rim are also rejected by the generic model).
  double face_radius_m = 0.06;
  /// Fewest accepted face pixels for a frame to be learnt, count.
  int min_pixels = 15;
  /// Frames learnt before the chroma is used, count. The depth gate already keeps the first
  /// locked frame from learning the wall behind the face; until the chroma is used, the
  /// generic locus's wood and floor crowd the hands out of the largest skin blobs
  /// (SkinBlobs::kMaxBlobs): at 5, hands raised in the first frames went unseen for 4 more
  /// frames.
  int warmup_frames = 1;
  /// Bounds on the learnt standard deviation along each chroma axis, unitless (normalised
  /// rg). The floor keeps a flat, noiseless face from narrowing the model to a single
  /// colour; the ceiling keeps a face mixed with background from widening it to the locus.
  double min_sd = 0.006;
  double max_sd = 0.03;
  /// Mahalanobis distance at which the weight falls to exp(-1/2), standard deviations. Wider
  /// lets wood back in, narrower thins the shaded hands.
  double width_sd = 1.5;
  /// Weight far from the learnt chroma, 0..1 (0 narrows the model, > 0 only reweights it).
  double weight_floor = 0.0;
  /// Bins per chroma axis of the reweighted table, count (a multiple of the generic model's).
  int bins = 128;
  /// Skin probability (generic model) a face pixel needs to be learnt, 0..1.
  double pixel_threshold = 0.25;
  /// Learn only the face pixels whose block-matching disparity puts them at the tracked head's
  /// depth, when the caller has a disparity map. The generic locus also takes beige walls and
  /// wood: a head estimate a few centimetres off a dark face learnt the wall behind it, the
  /// narrowed model then marked only the wall, and the track followed it away.
  bool depth_gate = true;
  /// Disparity tolerance of the depth gate: the larger of a share of the head's disparity and
  /// a floor, fraction and px. At 3 m and 320 px wide (11 px) that is +-1.7 px, ~45 cm.
  double depth_tolerance = 0.15;
  double depth_tolerance_px = 1.0;

  template <typename Archive>
  void serialize(Archive& a) {
    a("enabled", enabled);
    a("learn_rate", learn_rate, config::Range{0.001, 1.0});
    a("face_radius_m", face_radius_m, config::Range{0.005, 0.5});
    a("min_pixels", min_pixels, config::Range{1, 100000});
    a("warmup_frames", warmup_frames, config::Range{1, 1000});
    a("min_sd", min_sd, config::Range{0.0001, 0.5});
    a("max_sd", max_sd, config::Range{0.0001, 0.5});
    a("width_sd", width_sd, config::Range{0.1, 100.0});
    a("weight_floor", weight_floor, config::Range{0.0, 1.0});
    a("bins", bins, config::Range{2, 512});
    a("pixel_threshold", pixel_threshold, config::Range{0.0, 1.0});
    a("depth_gate", depth_gate);
    a("depth_tolerance", depth_tolerance, config::Range{0.0, 10.0});
    a("depth_tolerance_px", depth_tolerance_px, config::Range{0.0, 1000.0});
  }
  void validate() const {
    if (min_sd > max_sd) throw config::ConfigError("min_sd must not exceed max_sd");
  }
};

/// A person's skin chroma: a Gaussian over normalised (r, g).
struct SkinChroma {
  bool valid = false;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Identity();
  /// Bumped by the learner on every change, so a stage rebuilds its table only when needed.
  uint64_t version = 0;
};

/// Where the face is expected in a block-matching disparity map (see Blobs3DMeasurement).
struct FaceDepth {
  /// CV_16S disparity in 1/16 px of the image learnt from (<= 0: no match).
  const cv::Mat* disparity = nullptr;
  /// Disparity of the tracked head, px.
  double disparity_px = 0.0;
};

/// Learns a person's skin chroma from face pixels (serial; allocation-free).
class SkinChromaLearner {
 public:
  /// `generic` must outlive the learner.
  SkinChromaLearner(const SkinModel& generic, const SkinAdaptationConfig& config = {});
  /// Learns from the pixels of BGR8 `bgr` within `radius_px` of `centre_px` that the generic
  /// model accepts and, with `depth` and depth_gate, whose disparity is the head's within the
  /// tolerance. Returns whether the frame had enough of them to be learnt. Throws
  /// std::invalid_argument for an image that is not BGR8 or a map of another size or type.
  bool learn(const cv::Mat& bgr, const Eigen::Vector2f& centre_px, float radius_px,
             const FaceDepth& depth = {});
  /// Forgets the person (track lost).
  void reset();
  /// The chroma to use: invalid until warmup_frames have been learnt.
  SkinChroma chroma() const;
  int frames_learnt() const { return frames_; }

 private:
  const SkinModel& generic_;
  SkinAdaptationConfig config_;
  Eigen::Vector2d mean_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov_ = Eigen::Matrix2d::Zero();
  int frames_ = 0;
  uint64_t version_ = 0;
};

/// The generic skin model reweighted by a learnt chroma (see the file comment).
class AdaptiveSkinModel {
 public:
  /// `generic` must outlive the model. Throws config::ConfigError when config.bins is not a
  /// multiple of the generic model's bins.
  AdaptiveSkinModel(const SkinModel& generic, const SkinAdaptationConfig& config = {});
  /// The chroma for the next back_project calls; an invalid one selects the generic model.
  /// Rebuilds the table when the chroma changed; allocates nothing.
  void set_chroma(const SkinChroma& chroma);
  bool adapted() const { return adapted_; }
  /// As SkinModel::back_project, with the reweighted model when adapted.
  void back_project(const cv::Mat& bgr, cv::Mat& out) const;
  /// Probability of one colour, 0..1.
  float probability(int b, int g, int r) const;

 private:
  const SkinModel& generic_;
  SkinAdaptationConfig config_;
  bool adapted_ = false;
  uint64_t version_ = 0;
  ChromaTable table_;  ///< the reweighted model, config.bins per axis
};

}  // namespace hmc::cues
