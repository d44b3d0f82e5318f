// The body against the person's region in depth, both ways (issue 26, item 2): a generative
// silhouette term that needs no colour. The person detector's best region (its holes filled)
// is the measured silhouette; the model's silhouette is its segments' axes, each a capsule of
// its cone's radius. Per particle:
//  - model -> region: the mean, over 5 samples along every active segment's axis, of the
//    image distance from the sample's projection to the region (its distance transform), less
//    the cone's projected radius, in metres at the sample's depth;
//  - region -> model (full body only): the mean, over up to max_samples pixels spread over the
//    region's upper body (what lies above the hips; the model has no legs), of the image
//    distance to the nearest projected capsule, in metres at the pixel's depth.
// Each distance is truncated at truncate_m; D is the mean of the two directions (just the first
// with a partial mask, whose missing parts would otherwise be paid for by the ones present).
// Frames: C is the rectified left camera frame; pixels are those of the cue processing size.
// Thread-safety: silhouette_samples is reentrant (writes only `out`); silhouette_score is pure,
// thread-safe and allocation-free.
#pragma once

#include <optional>
#include <vector>

#include "core/config.h"
#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/person/person_detector.h"

namespace hmc::cues {

struct SilhouetteConfig {
  /// Score the body against the best person region (needs cue 3d's disparity map and the
  /// person stage, which runs with monitor.enabled), true/false.
  bool enabled = true;
  /// Likelihood sigma of the silhouette distance D, m.
  double sigma_m = 0.05;
  /// Truncation of each sample's distance, m.
  double truncate_m = 0.3;
  /// Region pixels taken for the region -> model direction, count.
  int max_samples = 48;
  /// The upper body: region pixels at least this share of the region's height above the
  /// floor (of its visible height without a floor), ratio.
  double upper_body_from = 0.5;

  template <typename Archive>
  void serialize(Archive& a) {
    a("enabled", enabled);
    a("sigma_m", sigma_m, config::Range{0.001, 10.0});
    a("truncate_m", truncate_m, config::Range{0.01, 10.0});
    a("max_samples", max_samples, config::Range{1, 1024});
    a("upper_body_from", upper_body_from, config::Range{0.0, 1.0});
  }
};

/// One region pixel of the region -> model direction: its position, px, and depth, m.
struct SilhouetteSample {
  float u = 0.0f, v = 0.0f, z = 0.0f;
};

/// The best region's silhouette for silhouette_score, computed once per frame.
struct Silhouette {
  const PersonMeasurement* person = nullptr;  ///< its best_distance, intrinsics (not owned)
  std::vector<SilhouetteSample> samples;      ///< upper-body region pixels
  bool valid = false;                         ///< a best region with a distance transform
};

/// Fills `out` from `person` (which must outlive it): up to config.max_samples pixels on a
/// regular grid over the upper body of the region of candidates[candidate] (the best by
/// default; only the best has its holes filled, since only it has a distance transform).
/// Invalid without that candidate. Reuses out.samples' storage.
void silhouette_samples(const PersonMeasurement& person, const SilhouetteConfig& config,
                        Silhouette& out, int candidate = 0);

/// D of the file comment, m; nothing when `s` is invalid or no axis sample is in front of the
/// camera. `both_ways` adds the region -> model direction.
std::optional<float> silhouette_score(const SegmentAxes& axes, const Silhouette& s, bool both_ways,
                                      double truncate_m);

}  // namespace hmc::cues
