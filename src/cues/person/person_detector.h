// Person detection from stereo depth alone (issue 26): no colour, so a skin-coloured wall or
// a bystander's clothes cannot make or break it. Per frame, from the block-matching disparity
// map of the rectified left image (Blobs3DMeasurement::disparity):
//  1. metric depth per pixel (fx * baseline / disparity);
//  2. the floor plane (given, e.g. from the rig's FloorPlane, or estimated by a deterministic
//     RANSAC over the lower half of the image) and every point within floor_margin_m of it or
//     below it removed, so people standing on it are not joined through it;
//  3. connected regions of depth continuity: 4-neighbours (or across a one-pixel hole) are
//     joined when their disparities differ by less than continuity_m_per_m * fx_baseline / z +
//     continuity_noise_px, i.e. a depth step that grows with depth;
//  4. regions of human size and shape kept (height of the top above the floor, or the visible
//     height without a floor; width; depth extent; distance); walls, floor remnants and
//     furniture fail these gates (a wall is wider than a person, a cabinet's top is not at a
//     head's height);
//  5. the survivors ranked by a score: size plausibility, a head-and-shoulders profile (the
//     top of the region narrower than the shoulder band below it), nearness and an optional
//     face box inside the head band.
// Frames: C is the rectified left camera frame (x right, y down, z forward), metres; pixels
// are those of the image the disparity map was computed on (the cue processing size).
// Thread-safety: PersonDetector is thread-compatible (scratch buffers; one thread calls
// process at a time); on_person and floor_in_camera are pure and reentrant.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "core/config.h"
#include "model/calibration.h"

namespace hmc::cues {

struct Blobs3DMeasurement;

/// A plane in C: points p with normal_C.dot(p - point_C) == 0; normal_C is unit and points up
/// (away from the floor, towards the camera side), m.
struct PlaneC {
  Eigen::Vector3d normal_C{0.0, -1.0, 0.0};
  Eigen::Vector3d point_C = Eigen::Vector3d::Zero();
  /// Signed height of p_C above the plane, m (negative below it).
  double height_of(const Eigen::Vector3d& p_C) const { return normal_C.dot(p_C - point_C); }
};

/// The floor of `floor_W` (W) in C, given T_W_C (C -> W, PreprocessedFrame::T_W_C).
PlaneC floor_in_camera(const model::FloorPlane& floor_W, const Eigen::Isometry3d& T_W_C);

struct PersonDetectorConfig {
  /// Distance range of a person (median depth of the region), m.
  double min_distance_m = 0.8;
  double max_distance_m = 5.0;
  /// Depths beyond this are ignored altogether (far walls, mismatches), m.
  double max_depth_m = 8.0;
  /// Points within this of the floor or below it are floor, m.
  double floor_margin_m = 0.08;
  /// Estimate the floor when the input has none, true/false.
  bool estimate_floor = true;
  /// Floor RANSAC: hypotheses per frame (seeded alike each frame: deterministic), count.
  int floor_iterations = 80;
  /// Floor RANSAC inlier distance, m.
  double floor_inlier_m = 0.05;
  /// Largest angle between the floor normal and C's up (-y), rad: the head's tilt range.
  double floor_max_tilt_rad = 0.7;
  /// Smallest number of inliers (of the samples on a 4 px grid of the lower half) for an
  /// estimated floor, count.
  int floor_min_inliers = 120;
  /// Depth continuity: neighbours are joined when their depths differ by less than this per
  /// metre of depth (per pixel step) plus the disparity noise below, m/m.
  double continuity_m_per_m = 0.02;
  /// Disparity noise allowed between neighbours on top of the depth step, px.
  double continuity_noise_px = 0.25;
  /// Smallest metric area of a region worth measuring (sum of z^2 / (fx fy)), m^2.
  double min_area_m2 = 0.08;
  /// Height of the region's top above the floor (or its visible height without a floor, or
  /// a lower bound when the region touches the top image edge), m.
  double min_height_m = 0.5;
  double max_height_m = 2.1;
  /// Smallest visible vertical extent (top to bottom of the region), m.
  double min_visible_m = 0.4;
  /// Width of the region between its 5th and 95th column percentiles, m (outstretched
  /// arms are thin and mostly trimmed).
  double min_width_m = 0.25;
  double max_width_m = 1.3;
  /// Largest bounding-box width (arms outstretched) of a region worth measuring, m: a wall
  /// seen across the image is dropped before its percentiles are taken.
  double max_span_m = 2.4;
  /// Depth extent between the 5th and 95th depth percentiles, m.
  double max_depth_extent_m = 0.9;
  /// Score weights: size plausibility, head-and-shoulders profile, nearness (each term in
  /// 0..1), and the bonus for a face box in the head band, unitless.
  double size_weight = 0.45;
  double profile_weight = 0.35;
  double near_weight = 0.2;
  double face_bonus = 0.3;
  /// Head band (from the top down) and shoulder band, m below the region's top.
  double head_band_m = 0.2;
  double shoulder_band_from_m = 0.3;
  double shoulder_band_to_m = 0.45;
  /// Fill the best mask's enclosed holes (unmatched or speckle pixels: clothing without
  /// texture) before its distance transform, true/false.
  bool fill_holes = true;
  /// Most candidates reported (and labelled), count (<= 255).
  int max_candidates = 8;

  template <typename Archive>
  void serialize(Archive& a) {
    a("min_distance_m", min_distance_m, config::Range{0.1, 50.0});
    a("max_distance_m", max_distance_m, config::Range{0.2, 50.0});
    a("max_depth_m", max_depth_m, config::Range{0.2, 10.0});
    a("floor_margin_m", floor_margin_m, config::Range{0.0, 1.0});
    a("estimate_floor", estimate_floor);
    a("floor_iterations", floor_iterations, config::Range{1, 10000});
    a("floor_inlier_m", floor_inlier_m, config::Range{0.001, 1.0});
    a("floor_max_tilt_rad", floor_max_tilt_rad, config::Range{0.0, 1.5});
    a("floor_min_inliers", floor_min_inliers, config::Range{3, 100000});
    a("continuity_m_per_m", continuity_m_per_m, config::Range{0.0, 1.0});
    a("continuity_noise_px", continuity_noise_px, config::Range{0.0, 16.0});
    a("min_area_m2", min_area_m2, config::Range{0.0, 10.0});
    a("min_height_m", min_height_m, config::Range{0.0, 5.0});
    a("max_height_m", max_height_m, config::Range{0.1, 5.0});
    a("min_visible_m", min_visible_m, config::Range{0.0, 5.0});
    a("min_width_m", min_width_m, config::Range{0.0, 5.0});
    a("max_width_m", max_width_m, config::Range{0.05, 10.0});
    a("max_span_m", max_span_m, config::Range{0.1, 20.0});
    a("max_depth_extent_m", max_depth_extent_m, config::Range{0.01, 10.0});
    a("size_weight", size_weight, config::Range{0.0, 10.0});
    a("profile_weight", profile_weight, config::Range{0.0, 10.0});
    a("near_weight", near_weight, config::Range{0.0, 10.0});
    a("face_bonus", face_bonus, config::Range{0.0, 10.0});
    a("head_band_m", head_band_m, config::Range{0.01, 1.0});
    a("shoulder_band_from_m", shoulder_band_from_m, config::Range{0.0, 2.0});
    a("shoulder_band_to_m", shoulder_band_to_m, config::Range{0.01, 2.0});
    a("fill_holes", fill_holes);
    a("max_candidates", max_candidates, config::Range{1, 255});
  }
  /// Throws config::ConfigError naming the fields of an empty range.
  void validate() const;
};

/// What the detector reads. The Mats share the caller's buffers.
struct PersonInput {
  /// Block-matching disparity of the left image, CV_16S in 1/16 px (<= 0: no match).
  cv::Mat disparity;
  /// Intrinsics of that image, px.
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  /// fx * baseline, px m (depth = fx_baseline / disparity).
  double fx_baseline = 0.0;
  /// The floor in C when known (floor_in_camera); otherwise estimated (estimate_floor).
  std::optional<PlaneC> floor_C;
  /// Face boxes in the same image (e.g. Blobs3DMeasurement::faces), px; may be empty.
  std::span<const cv::Rect> faces;
};

/// The input from cue 3d's measurement: its disparity map, the rig's intrinsics at the
/// processing size, its faces, and the floor in C when `floor_W` is given (T_W_C as in
/// PreprocessedFrame). `m` must outlive the returned input (it views m's faces).
PersonInput person_input(const Blobs3DMeasurement& m, double fx, double fy, double cx, double cy,
                         const std::optional<model::FloorPlane>& floor_W,
                         const Eigen::Isometry3d& T_W_C);

struct PersonCandidate {
  cv::Rect box;    ///< bounding box, px
  int pixels = 0;  ///< pixels in the region, count
  int label = 0;   ///< its value in PersonMeasurement::labels (rank + 1)
  Eigen::Vector3d centroid_C = Eigen::Vector3d::Zero();  ///< mean of its 3D points, C, m
  Eigen::Vector3d top_C = Eigen::Vector3d::Zero();       ///< top of the head, C, m
  /// Height of the top above the floor (the visible height without a floor), m.
  double height_m = 0.0;
  double width_m = 0.0;         ///< 5th-95th column percentile width, m
  double depth_extent_m = 0.0;  ///< 5th-95th depth percentile extent, m
  double distance_m = 0.0;      ///< median depth, m
  double visible_m = 0.0;       ///< vertical extent of the region, m
  /// Shoulder band width / head band width, ratio (0 without a head band).
  double shoulder_head_ratio = 0.0;
  bool cut_top = false;  ///< touches the top image edge (height is a lower bound)
  bool face = false;     ///< a face box lies in its head band
  /// Ranking score: size_weight * size + profile_weight * profile + near_weight * nearness
  /// (+ face_bonus with a face); 0..1 without the face bonus, unitless.
  double score = 0.0;
};

struct PersonMeasurement {
  /// Candidates, best score first.
  std::vector<PersonCandidate> candidates;
  /// CV_8U: 0 background, k for candidates[k - 1].
  cv::Mat labels;
  /// CV_32F metric depth of every matched pixel within max_depth_m, m (0: none).
  cv::Mat depth;
  /// CV_32F distance of each pixel to the best candidate's mask (its enclosed holes filled,
  /// fill_holes), px (0 inside); empty without a candidate.
  cv::Mat best_distance;
  /// The floor used (given or estimated), C; none when unknown and not found.
  std::optional<PlaneC> floor_C;
  bool floor_estimated = false;  ///< floor_C came from the RANSAC
  /// The input's intrinsics, for on_person.
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0, fx_baseline = 0.0;
};

class PersonDetector {
 public:
  /// Throws config::ConfigError for an invalid config.
  explicit PersonDetector(const PersonDetectorConfig& config = {});
  /// Throws std::invalid_argument for an empty or non-CV_16S disparity map or non-positive
  /// intrinsics. Buffers of `out` are reused frame after frame (no allocation once warmed
  /// up at a size, apart from OpenCV's distance transform scratch).
  void process(const PersonInput& in, PersonMeasurement& out);
  const PersonDetectorConfig& config() const { return config_; }

 private:
  /// A connected foreground region's first-pass statistics.
  struct Region {
    int pixels = 0;
    double area_m2 = 0.0;                ///< sum of z^2 / (fx fy), m^2
    double sum_z = 0.0;                  ///< m
    int u0 = 0, v0 = 0, u1 = 0, v1 = 0;  ///< inclusive bounding box, px
  };
  void estimate_floor(const PersonMeasurement& out, std::optional<PlaneC>& floor);
  void measure(const PersonInput& in, PersonMeasurement& out);

  PersonDetectorConfig config_;
  std::vector<int32_t> parent_;   ///< union-find forest over pixels (-1: not foreground)
  std::vector<int32_t> region_;   ///< region index of each root pixel
  std::vector<float> disparity_;  ///< disparity per pixel, px (0: none or not foreground)
  std::vector<Region> regions_;
  std::vector<int> examined_;  ///< indices into regions_ passing the cheap gates
  /// Regions measured in full per frame (after the cheap gates, in raster order), count.
  static constexpr int kMaxExamined = 64;
  static constexpr double kDepthBinM = 0.01;  ///< depth histogram bin, m
  static constexpr int kDepthBins = 1024;     ///< covers max_depth_m up to 10 m
  std::vector<int> depth_hist_;               ///< per-region depth histogram
  std::vector<float> floor_u_;                ///< per-column part of the floor height
  std::vector<int> row_count_, col_count_;
  std::vector<Eigen::Vector3f> floor_samples_;
  std::vector<PersonCandidate> scratch_candidates_;
  std::vector<int> candidate_region_;
  cv::Mat inverted_;  ///< 255 outside the best mask, 0 inside
};

/// Whether p_C (C, m) projects into candidate `candidate`'s mask at a consistent depth: some
/// pixel of the 5 x 5 window around its projection belongs to that candidate and lies within
/// `tolerance_m` of p_C's depth, or p_C falls in a hole of it (the candidate at a consistent
/// depth within 0.4 m in three of the four image directions: clothing without texture) (a body
/// point is behind the surface the camera sees, so the tolerance should cover half a torso). False
/// for an invalid candidate index or z <= 0.1 m. Pure, allocation-free.
bool on_person(const PersonMeasurement& m, int candidate, const Eigen::Vector3d& p_C,
               double tolerance_m = 0.3);

}  // namespace hmc::cues
