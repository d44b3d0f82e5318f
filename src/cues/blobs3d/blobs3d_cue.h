// Cue `3d`, 3D skin blobs (paper IV-A.4). Per frame: skin probability (the skin model,
// narrowed to the person's skin chroma while tracking, see skin_adaptation.h) and skin blobs
// in both rectified images (small nearby blobs merged, see SkinBlobDetector), left/right blobs
// matched (same rows up to a tolerance, disparity within the working depth range, similar area and
// chromaticity; greedy by cost, one-to-one), the centroid disparity refined by matching the
// left blob's grey pixels along the row (zero-mean SAD, sub-pixel), then triangulated into C
// then W.
//
// Labelling (the paper's "simple heuristics involving detected blob 3D position and a face
// detector"), among blobs of plausible metric area that moved recently (min_moving_fraction):
//  - head: the largest triangulated blob whose left centroid lies in a Viola-Jones face box
//    (largest face first). Without a face, the blob whose metric area (pixel area scaled by
//    depth^2 / f^2) is nearest a face's (head_area_m2, in log ratio; or the largest with
//    head_area_m2 = 0); blobs whose metric area is implausible for a head or hand are never
//    used.
//  - head candidates: without a face, every blob of plausible metric area (most head-like
//    first, as for the head) is a head candidate and a particle's head is scored against the
//    nearest of them (head_nearest_candidate), so a skin-coloured object larger than the face
//    (wooden furniture, a photograph) cannot capture the head term; with a face, only the
//    face-labelled blob. A face joined by a raised hand (head_hand_area_m2) also offers its
//    end nearer the model head, each of its ends triangulated at its own disparity.
//  - hand points: a blob's centroid, or for a long blob (a bare forearm joined to its hand) the
//    two ends of its long axis moved back to the palm (hand_at_blob_ends); a model hand is
//    compared with the nearer.
//  - hands: the two largest remaining blobs by metric area, unlabelled. Each particle pairs
//    its model hands with them by the cheaper of the two assignments, so crossed arms or a
//    person turned away cannot swap left and right; with one hand blob, the nearer model hand
//    takes it. With hand_nearest_candidate (default) each model hand instead takes the nearest
//    plausible blob other than the one its model head took, or that blob's end away from the
//    model head when it is a face joined by a raised hand (head_hand_area_m2).
// Per particle: D = mean over the available terms (head, and hands for the full-body mask) of
// min(truncate_m, |H_model - H_blob|), m; a blob truncate_m or more from the model head is not
// the head's, so a model hand may take it. With explain_blobs, and while the track is locked,
// the mean also takes one term per hand candidate other than the model head's blob: its
// distance to the nearer model hand, so a raised hand that neither model hand reaches costs
// even when both rest on other skin (for a long blob, the nearer of its two ends).
// With no usable term the cue is absent: it returns no value and the likelihood leaves it out
// (no penalty).
//
// Body depth (body_depth, an addition to the paper): the skin blobs place only the head and
// hands, so a torso turned 60 degrees or an arm folded across the chest instead of reaching
// forward costs them nothing. The stage also computes a block-matching disparity map of the
// pair, and the likelihood adds a second term: the mean over samples along every segment's
// axis of min(body_depth_truncate_m, |model surface depth - measured depth|), m, where the
// model surface is the axis brought one cone radius (towards the camera) nearer; samples
// without a disparity are skipped, and with fewer than 4 the term is absent.
// Thread-safety: Blobs3DPrepare is stateful (scratch, face detector) and runs on one thread at
// a time; blobs3d_score is pure, thread-safe and allocation-free.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "core/config.h"
#include "cues/blobs3d/face_detector.h"
#include "cues/preprocess/motion_mask.h"
#include "cues/preprocess/preprocessed_frame.h"
#include "cues/skin/skin_adaptation.h"
#include "cues/skin/skin_blobs.h"
#include "cues/skin/skin_cue.h"
#include "cues/skin/skin_model.h"
#include "model/projector.h"
#include "model/stereo_rig.h"

namespace hmc::cues {

struct StereoMatchConfig {
  /// Largest row difference of matched centroids, px (also at least a fifth of the blob
  /// height, since a blob cut differently in the two images moves its centroid).
  double epipolar_tolerance_px = 3.0;
  /// Largest ratio of the larger to the smaller blob area, unitless.
  double max_area_ratio = 2.5;
  /// Largest distance between mean normalised (r, g) chromaticities, unitless.
  double max_chroma_distance = 0.05;
  /// Working depth range; bounds the disparity searched, m.
  double min_depth_m = 0.5;
  double max_depth_m = 6.0;
  /// Refine a matched pair's centroid disparity by intensity matching of the left blob's
  /// pixels within this many pixels of it (0 = centroids only), px. At 320 px and 2.5 m one
  /// pixel of disparity is ~17 cm of depth, and a blob cut differently in the two images
  /// (face merged with the neck or a white collar in one view) moves its centroid by several.
  double refine_disparity_px = 6.0;
  /// Check each pair's disparity against the median of the block-matching map (body_depth)
  /// over the left blob's skin: a blob cut differently in the two images, or matched to the
  /// wrong partner, can put a face at a third of its depth. Where they disagree by more than
  /// max(block_tolerance_px, block_tolerance * dense), the dense median (refined) is used.
  bool check_block_matching = true;
  double block_tolerance_px = 2.0;  ///< px
  double block_tolerance = 0.2;     ///< fraction of the dense disparity
  /// Smallest share of the blob's skin pixels with a block-matching disparity, fraction.
  double min_block_fraction = 0.2;

  template <typename Archive>
  void serialize(Archive& a) {
    a("epipolar_tolerance_px", epipolar_tolerance_px, config::Range{0.1, 100.0});
    a("max_area_ratio", max_area_ratio, config::Range{1.0, 100.0});
    a("max_chroma_distance", max_chroma_distance, config::Range{0.0, 2.0});
    a("min_depth_m", min_depth_m, config::Range{0.05, 100.0});
    a("max_depth_m", max_depth_m, config::Range{0.1, 1000.0});
    a("refine_disparity_px", refine_disparity_px, config::Range{0.0, 100.0});
    a("check_block_matching", check_block_matching);
    a("block_tolerance_px", block_tolerance_px, config::Range{0.0, 100.0});
    a("block_tolerance", block_tolerance, config::Range{0.0, 10.0});
    a("min_block_fraction", min_block_fraction, config::Range{0.0, 1.0});
  }
  void validate() const {
    if (min_depth_m >= max_depth_m) {
      throw config::ConfigError("min_depth_m must be below max_depth_m");
    }
  }
};

struct Blobs3DConfig {
  /// Standard deviation of D, m.
  double sigma = 0.10;
  /// Each model-to-blob distance is truncated here, so one mismatched blob costs a bounded
  /// amount, m.
  double truncate_m = 0.5;
  /// What a face turned away, or a palm behind the torso or head, or either out of the image
  /// (model::CameraView of the left camera) costs instead of its distance to a blob, m: it can
  /// make no blob. Half the truncation, so that tucking a badly placed hand behind the torso
  /// is no escape.
  double hidden_part_m = 0.25;
  /// With the body depth scored (body_depth), a visible model palm whose projection is not on
  /// skin and whose surroundings the block-matching map sees more than occlusion_margin_m
  /// nearer than both the palm and the person's front is behind the scene (a table, a counter,
  /// a box held up): it costs hidden_part_m here and SkinConfig::occluded_hand_px in cue sd
  /// instead of being pulled onto skin elsewhere. A hand hidden by a table had been drawn onto
  /// the face or the other hand, true/false.
  bool scene_occlusion = true;
  /// How much nearer than the palm and the person's front the occluder must be, m.
  double occlusion_margin_m = 0.2;
  /// While the track is locked (hand_nearest_candidate), two visible model hands cannot both
  /// take one hand point: the pair scores the cheaper of either hand keeping its nearest point
  /// and the other taking its next. Otherwise a hand that a table hides, or that hangs on a
  /// dark sleeve, is drawn onto the other hand's blob and stays there, true/false.
  bool exclusive_hands = true;
  /// Blob metric area bounds for a head or hand, m^2 (pixel area * depth^2 / (fx * fy)).
  double min_metric_area_m2 = 0.0008;
  double max_metric_area_m2 = 0.08;
  /// Moves the triangulated head blob this far away from the camera along its ray before it
  /// is compared with the model's head centre (the face silhouette is in front of it), m.
  double head_offset_m = 0.0;
  /// Label the head with the face detector (otherwise by metric area alone). Off: the Haar
  /// cascade is far over the frame budget at 320x240 on the 2-core target, and it fires on hands
  /// and textured shirts, which mislabels the head. On suits close range, where faces are large
  /// and speed matters less.
  bool use_face_detector = false;
  /// Without a face, score the model head against the nearest blob of plausible metric area
  /// instead of the single largest one, true/false.
  bool head_nearest_candidate = true;
  /// Typical skin area of a face seen from the front, neck included, m^2. Without a face,
  /// head candidates are ranked by |log(area / head_area_m2)|, so a far skin-coloured patch of
  /// the wall, whose metric area grows with depth^2, does not outrank the face; 0 ranks them
  /// by largest metric area first.
  double head_area_m2 = 0.035;
  /// Score each model hand against the nearest plausible blob other than the one the model
  /// head took, instead of against the two largest remaining blobs (which are furniture in a
  /// cluttered room as often as hands), true/false.
  bool hand_nearest_candidate = true;
  /// With hand_nearest_candidate, also score each hand candidate (other than the model head's
  /// blob) by its distance to the nearer model hand, so a blob no model hand explains costs,
  /// true/false.
  bool explain_blobs = true;
  /// While the track is locked (hand_nearest_candidate), a model hand may also take a blob of
  /// plausible area that has not moved (min_moving_fraction) and lies at least 0.25 m below
  /// the model head (W's y is down): a hand resting at the side is still, and without this
  /// its true place cost the truncation. Such blobs never need explaining and are never
  /// proposed, so still furniture cannot call a hand over, true/false.
  bool static_hands_while_locked = true;
  /// Search faces only around the largest triangulated skin blobs (upscaled when small)
  /// rather than in the whole image: much cheaper, and finds smaller faces.
  bool face_on_skin_blobs_only = true;
  /// How many skin blobs, largest metric area first, are searched for a face, count.
  int face_candidates = 3;
  /// Smallest share of a blob's left-image pixels that moved within motion.memory_s for it to
  /// be a head or hand, fraction (0 = no motion gate). People move; skin-coloured furniture,
  /// wood and photographs on the wall do not, and without the gate they become head and hand
  /// candidates that re-initialisation jumps to.
  double min_moving_fraction = 0.1;
  /// Motion mask of the gate, on the left grey image. Its threshold is above the sensor
  /// noise of textured furniture, its memory shorter than the moving edges' so that a static
  /// object is recognised sooner, and the first frame counts as motion for 0.3 s only.
  MotionMaskConfig motion{30, 1.0, 2, 0.3};
  /// How skin pixels are grouped into blobs, in each image.
  SkinBlobConfig blobs;
  /// How a blob of the left image is matched in the right one and triangulated.
  StereoMatchConfig match;
  /// The Viola-Jones face detector that labels the head blob (use_face_detector).
  FaceDetectorConfig face;
  /// Also score the depth of the whole body's front surface against a block-matching
  /// disparity map of the pair (skin blobs alone leave the torso's turn and the arms' reach
  /// unseen), true/false.
  bool body_depth = true;
  /// Standard deviation of the body-depth distance, m.
  double body_depth_sigma_m = 0.1;
  /// Each body-depth sample's error is truncated here (a sample on the background), m.
  double body_depth_truncate_m = 0.3;
  /// Disparity search range of the block matcher, px (rounded up to a multiple of 16).
  int body_depth_disparities = 48;
  /// Block size of the block matcher, px (odd).
  int body_depth_block_px = 11;
  /// Place a long blob's hand at its ends rather than at its centroid: a bare forearm joins
  /// the hand's skin, and that blob's centroid sits mid-forearm, 15-25 cm from the hand. Each
  /// end of the blob's long axis, moved hand_inset_m back inside, is a hand point; the model
  /// hand takes the nearer one, true/false.
  bool hand_at_blob_ends = true;
  /// From the end of a blob's long axis back to the palm centre, m (the palm centre sits about
  /// 60% of the 18 cm hand from the fingertips; fingers are thin and partly lost to the
  /// opening).
  double hand_inset_m = 0.09;
  /// A long head blob (hand_at_blob_ends) larger than this is a face joined by a hand raised in
  /// front of or beside it: its end away from the model head is also a hand point for the
  /// model hands, its end nearer the model head is the face for the model head, and both ends
  /// are hand proposals. Each end of a blob this large is triangulated at its own disparity
  /// (refined around the end), since a hand before the face is 15-45 cm nearer. Otherwise that
  /// hand has no blob at all, m^2 (0 = never; a face with the neck's skin is 0.025-0.045).
  double head_hand_area_m2 = 0.055;

  template <typename Archive>
  void serialize(Archive& a) {
    a("body_depth", body_depth);
    a("body_depth_sigma_m", body_depth_sigma_m, config::Range{0.001, 10.0});
    a("body_depth_truncate_m", body_depth_truncate_m, config::Range{0.01, 10.0});
    a("body_depth_disparities", body_depth_disparities, config::Range{16, 256});
    a("body_depth_block_px", body_depth_block_px, config::Range{5, 51});
    a("hand_at_blob_ends", hand_at_blob_ends);
    a("hand_inset_m", hand_inset_m, config::Range{0.0, 1.0});
    a("head_hand_area_m2", head_hand_area_m2, config::Range{0.0, 10.0});
    a("sigma", sigma, config::Range{0.001, 10.0});
    a("truncate_m", truncate_m, config::Range{0.01, 10.0});
    a("hidden_part_m", hidden_part_m, config::Range{0.0, 10.0});
    a("scene_occlusion", scene_occlusion);
    a("occlusion_margin_m", occlusion_margin_m, config::Range{0.0, 10.0});
    a("exclusive_hands", exclusive_hands);
    a("min_metric_area_m2", min_metric_area_m2, config::Range{0.0, 10.0});
    a("max_metric_area_m2", max_metric_area_m2, config::Range{0.0, 10.0});
    a("head_offset_m", head_offset_m, config::Range{-0.5, 0.5});
    a("use_face_detector", use_face_detector);
    a("head_nearest_candidate", head_nearest_candidate);
    a("head_area_m2", head_area_m2, config::Range{0.0, 10.0});
    a("hand_nearest_candidate", hand_nearest_candidate);
    a("explain_blobs", explain_blobs);
    a("static_hands_while_locked", static_hands_while_locked);
    a("face_on_skin_blobs_only", face_on_skin_blobs_only);
    a("face_candidates", face_candidates, config::Range{1, 16});
    a("min_moving_fraction", min_moving_fraction, config::Range{0.0, 1.0});
    a("motion", motion);
    a("blobs", blobs);
    a("match", match);
    a("face", face);
  }
  void validate() const {
    if (min_metric_area_m2 >= max_metric_area_m2) {
      throw config::ConfigError("min_metric_area_m2 must be below max_metric_area_m2");
    }
  }
};

/// One triangulated skin blob.
struct Blob3D {
  Eigen::Vector3d p_C = Eigen::Vector3d::Zero();  ///< centroid in C, m
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< centroid in W, m
  /// For a long blob (hand_at_blob_ends, has_ends): the two ends of its long axis, hand_inset_m
  /// inside, at the blob's depth (each at its own for a face joined by a hand,
  /// Blobs3DMeasurement::may_hold_hand), W, m. A hand in the blob is at one of them; in any
  /// other blob it is at the centroid (hand_point()).
  std::array<Eigen::Vector3d, 2> ends_W{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  bool has_ends = false;

  int hand_point_count() const { return has_ends ? 2 : 1; }
  const Eigen::Vector3d& hand_point(int i) const { return has_ends ? ends_W[i] : p_W; }
  /// The index of the end nearer `p_W` (0 on a tie); needs has_ends.
  int nearer_end(const Eigen::Vector3d& p_W) const {
    return (ends_W[0] - p_W).squaredNorm() <= (ends_W[1] - p_W).squaredNorm() ? 0 : 1;
  }
  float metric_area_m2 = 0.0f;   ///< approximate skin area, m^2
  float moving_fraction = 1.0f;  ///< share of its left pixels that moved recently, fraction
  int left = -1;                 ///< index into the left blobs
  int right = -1;                ///< index into the right blobs
};

/// Measurement of cue `3d` for one frame; also the detections the filters use to
/// (re-)initialise (head and hand positions in W, face boxes).
struct Blobs3DMeasurement {
  static constexpr int kMaxPoints = SkinBlobs::kMaxBlobs;
  std::array<cv::Mat, 2> probability;  ///< CV_8UC1 skin probability, left / right
  std::array<cv::Mat, 2> mask;         ///< CV_8UC1 skin blob masks, left / right
  cv::Mat motion;  ///< CV_8UC1 motion mask of the left image (255 = moved), when gated
  std::array<SkinBlobs, 2> blobs;           ///< 2D blobs, left / right, largest first
  std::array<Blob3D, kMaxPoints> points{};  ///< triangulated blobs
  int point_count = 0;
  Faces faces;                  ///< faces in the processed left image
  bool head_from_face = false;  ///< the head blob was labelled by a face
  /// Index into `points` of the head blob, or -1.
  int head = -1;
  /// Indices into `points` of up to two hand blobs (unlabelled), -1 when missing.
  std::array<int, 2> hands{-1, -1};
  /// Head blob position compared with the model (after head_offset_m), W, m.
  Eigen::Vector3d head_W = Eigen::Vector3d::Zero();
  /// Head candidates (after head_offset_m), W, m: head_W first, then (without a face) the other
  /// head-sized blobs by decreasing metric area; the tracker proposes under the first few.
  std::array<Eigen::Vector3d, kMaxPoints> head_candidates_W{};
  int head_candidate_count = 0;
  /// Leading entries of head_candidates_W the model head is scored against (1, or all of them
  /// with head_nearest_candidate and no face).
  int head_scored_candidates = 0;
  /// Index into `points` of each head candidate.
  std::array<int, kMaxPoints> head_candidate_points{};
  /// With hand_nearest_candidate: indices into `points` of every blob of plausible metric area,
  /// which each model hand is scored against (the nearest, other than the head's blob).
  std::array<int, kMaxPoints> hand_candidates{};
  int hand_candidate_count = 0;
  /// With static_hands_while_locked: the blobs of plausible area that have not moved.
  std::array<int, kMaxPoints> static_hand_candidates{};
  int static_hand_candidate_count = 0;
  float truncate_m = 0.5f;
  float hidden_part_m = 0.25f;     ///< Blobs3DConfig::hidden_part_m
  float head_hand_area_m2 = 0.0f;  ///< Blobs3DConfig::head_hand_area_m2
  /// Whether a blob of this metric area is large enough to be a face joined by a hand
  /// (Blobs3DConfig::head_hand_area_m2), m^2.
  bool may_hold_hand(float metric_area_m2) const {
    return head_hand_area_m2 > 0.0f && metric_area_m2 > head_hand_area_m2;
  }
  /// Whether `blob` is a head blob joined by a hand: that large, and long.
  bool holds_hand(const Blob3D& blob) const {
    return blob.has_ends && may_hold_hand(blob.metric_area_m2);
  }
  /// Block-matching disparity of the left image, CV_16S in 1/16 px (negative: no match); empty
  /// without body_depth.
  cv::Mat disparity;
  double fx_baseline = 0.0;  ///< fx * baseline, px m (depth = fx_baseline / disparity)
  /// fx_baseline * 16 / d for every value d of `disparity` from 0 to 16 x the matcher's
  /// disparities (entry 0 unused), m: the depth of a map pixel without a division per particle.
  std::vector<double> depth_of_disparity16;
  bool valid = false;

  int hand_count() const { return (hands[0] >= 0 ? 1 : 0) + (hands[1] >= 0 ? 1 : 0); }
  /// Whether the cue has anything to say for this part mask.
  bool available(model::PartMask mask) const {
    return valid && (head >= 0 || (mask == model::PartMask::kFullBody &&
                                   (hand_count() > 0 || hand_candidate_count > 0)));
  }
};

class Blobs3DPrepare {
 public:
  /// `model` and `rig` must outlive the stage. Throws (see FaceDetector) when the face
  /// detector is enabled and its cascade cannot be loaded.
  Blobs3DPrepare(const SkinModel& model, const model::StereoRig& rig,
                 const Blobs3DConfig& config = {}, const SkinAdaptationConfig& adapt = {});
  /// The person's skin chroma for the next frames (invalid: the generic model), see
  /// skin_adaptation.h. Call on the stage's thread before process().
  void set_skin_chroma(const SkinChroma& chroma) { skin_.set_chroma(chroma); }
  bool adapted() const { return skin_.adapted(); }
  /// Throws std::invalid_argument for bad input (see check_preprocessed) or a frame whose size
  /// is not the rig's processing size. `left_skin`, when given, is this frame's left skin as
  /// cue sd found it (SkinPrepare::find_skin) with the same skin model, chroma and blob settings
  /// and no motion mask: it is copied instead of found again (CueStages::shared_left_skin).
  void process(const PreprocessedFrame& in, Blobs3DMeasurement& out,
               const SkinMeasurement* left_skin = nullptr);
  const Blobs3DConfig& config() const { return config_; }

 private:
  void match_and_triangulate(const PreprocessedFrame& in, Blobs3DMeasurement& out) const;
  void find_faces(const cv::Mat& grey, Blobs3DMeasurement& out);
  void label(const Eigen::Isometry3d& T_W_C, Blobs3DMeasurement& out) const;
  bool plausible_area(const Blob3D& p) const {
    return p.metric_area_m2 >= config_.min_metric_area_m2 &&
           p.metric_area_m2 <= config_.max_metric_area_m2;
  }
  /// A head or hand candidate: of plausible area, and moved recently.
  bool plausible(const Blob3D& p) const {
    return plausible_area(p) && p.moving_fraction >= config_.min_moving_fraction;
  }
  void measure_motion(Blobs3DMeasurement& out) const;

  AdaptiveSkinModel skin_;
  const model::StereoRig& rig_;
  Blobs3DConfig config_;
  std::array<SkinBlobDetector, 2> detectors_;
  MotionMask motion_;
  std::unique_ptr<FaceDetector> face_;
  cv::Ptr<cv::StereoBM> block_matcher_;
};

/// One segment's axis in the rectified left camera frame C, for body_depth_score.
struct SegmentAxis {
  Eigen::Vector3d a_C = Eigen::Vector3d::Zero();  ///< proximal axis end, m
  Eigen::Vector3d b_C = Eigen::Vector3d::Zero();  ///< distal axis end, m
  double r_a = 0.0;                               ///< cone radius towards the camera at a, m
  double r_b = 0.0;                               ///< cone radius towards the camera at b, m
  double x_a = 0.0;                               ///< cone semi-axis along segment x at a, m
  double x_b = 0.0;                               ///< cone semi-axis along segment x at b, m
  /// Off-axis surface samples sit at p(t) + x(t) (front_C +- side_C): half a semi-axis along
  /// segment x, on the side of the cross-section that faces the camera.
  Eigen::Vector3d side_C = Eigen::Vector3d::Zero();
  Eigen::Vector3d front_C = Eigen::Vector3d::Zero();
  bool active = false;  ///< in the part mask
};
using SegmentAxes = std::array<SegmentAxis, model::kSegmentCount>;

/// Fills `out` with the axes of `pose`'s segments in `mask` in the left camera frame, T_C_W
/// mapping W into it; the radius towards the camera accounts for an elliptical cross-section.
void segment_axes(const model::BodyModel& body, const model::Pose& pose,
                  const Eigen::Isometry3d& T_C_W, model::PartMask mask, SegmentAxes& out);

/// Body-depth distance of cue 3d (see the file comment), m, or nothing when `m` has no
/// disparity map or fewer than 4 samples have a disparity. Pure, allocation-free.
std::optional<float> body_depth_score(const SegmentAxes& axes, const model::StereoRig& rig,
                                      const Blobs3DMeasurement& m, double truncate_m);

/// Whether the point p_C (left camera frame C, m) is behind the scene: of the block-matching
/// samples on a 5 x 5 grid (2 px apart) around its projection, at least 5 have a disparity and
/// at least 60 % of those lie more than `margin_m` nearer than both p_C and `front_z_m` (the
/// person's own front, so that the person's body is not taken for the occluder). False without
/// a map. Pure, allocation-free.
bool behind_scene(const Eigen::Vector3d& p_C, double front_z_m, const model::StereoRig& rig,
                  const Blobs3DMeasurement& m, double margin_m);

/// The median block-matching depth along the segment a_C -> b_C (left camera frame C, m) at 7
/// evenly spaced points, m, or nothing when fewer than 3 have a disparity. Pure,
/// allocation-free.
std::optional<double> measured_depth_along(const Eigen::Vector3d& a_C, const Eigen::Vector3d& b_C,
                                           const model::StereoRig& rig,
                                           const Blobs3DMeasurement& m);

/// D for cue `3d`, m, or nothing when the cue is absent for `view.mask`.
/// `explain_blobs`: also add the unexplained-blob terms (Blobs3DConfig::explain_blobs and the
/// track locked, see FrameMeasurements::locked). `exclusive_hands`: two visible model hands
/// cannot both take one hand point (Blobs3DConfig::exclusive_hands and the track locked).
/// `static_hands`: the model hands may also take the static hand candidates
/// (Blobs3DConfig::static_hands_while_locked and the track locked).
std::optional<float> blobs3d_score(const model::ModelView& view, const Blobs3DMeasurement& m,
                                   bool explain_blobs = false, bool exclusive_hands = false,
                                   bool static_hands = false);

}  // namespace hmc::cues
