// The randomised benchmark's scoring (issue 25): per clip and per split, the figures that say
// how the tracker does on worlds it was not tuned in — RMS error, its median and 90th
// percentile, gross failures (frames more than kGrossErrorM off), false confidence (gross
// failures while the status says tracking), frames to the first lock — and the same broken
// down by the factors the random world drew (skin type, distance, room, occlusion,
// bystander, adult or child).
//
// Every frame with truth and the person in view is scored, whatever the status: it is what
// poses.jsonl gives a user. A frame's error is the mean over the scored joints of the Euclidean
// error. A frame whose estimate is not finite has no error; it counts as a gross failure and
// is left out of the RMS, the median and the percentile. A frame whose person is out of view
// (walked out of the frame: mark_out_of_view) has no error to score; saying `tracking` there
// is false confidence all the same, since the track follows something else.
// Units: metres, frames. Thread-safety: plain functions on caller data.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "model/calibration.h"
#include "pipeline/eval/metrics.h"

namespace hmc::pipeline {

/// A frame is a gross failure when its mean joint error exceeds this, m.
inline constexpr double kGrossErrorM = 0.5;

/// What the random world of a clip drew (sim::WorldTags and the distance), for the breakdown.
struct ClipFactors {
  int skin_type = 0;  ///< Fitzpatrick phototype 1..6 (0: unknown)
  std::string room;
  std::string occlusion;
  std::string bystander;
  std::string person;
  double distance_m = 0.0;
};

struct ClipScore {
  std::string name;  ///< e.g. "dev-1001"
  ClipFactors factors;
  int frames = 0;            ///< frames with truth
  int estimated_frames = 0;  ///< of those, with a finite estimate
  /// Mean over joints of each joint's RMS over the estimated frames, m.
  double rms_m = 0.0;
  /// Median and 90th percentile over frames of the frame's mean joint error, m.
  double median_m = 0.0;
  double p90_m = 0.0;
  int out_of_view_frames = 0;  ///< of `frames`, the person out of view (not scored for error)
  int gross_frames = 0;
  /// Gross failures while the status is tracking, and tracking frames out of view.
  int false_confident_frames = 0;
  int tracking_frames = 0;
  int frames_to_lock = -1;  ///< frames before the first tracking frame; -1 never
  /// Share of the in-view frames.
  double gross_share() const {
    const int scored = frames - out_of_view_frames;
    return scored > 0 ? double(gross_frames) / scored : 0.0;
  }
  /// Share of all frames with truth.
  double false_confident_share() const {
    return frames > 0 ? double(false_confident_frames) / frames : 0.0;
  }
};

/// Marks the frames of `run` whose person the left camera cannot see: the truth head or the
/// midpoint of the truth shoulders projects outside the image, or lies nearer than 0.3 m.
/// `pan_tilt_rad(seq)` gives the head's angles at a frame (calib.ptu; ignored without one).
void mark_out_of_view(const model::StereoCalibration& calib,
                      const std::function<std::pair<double, double>(int64_t)>& pan_tilt_rad,
                      RunResult& run);

/// Scores one run of one clip. Throws std::invalid_argument when no frame has truth.
ClipScore score_clip(const RunResult& run, const std::string& name, const ClipFactors& factors);

/// Several seeded runs of one clip as one: the mean of their RMS, median, p90 and
/// frames-to-lock, and the sums of their frame counts.
ClipScore merge_runs(const std::vector<ClipScore>& runs);

/// One group of the breakdown: the clips sharing a factor's value.
struct GroupScore {
  std::string factor;  ///< "skin type", "distance", "room", "occlusion", "bystander", "person"
  std::string value;   ///< e.g. "V", "2-3 m", "skin_like"
  int clips = 0;
  double rms_mean_m = 0.0;
  double gross_share = 0.0;            ///< over the group's frames
  double false_confident_share = 0.0;  ///< over the group's frames
};

struct BenchmarkSummary {
  int clips = 0;
  double rms_mean_m = 0.0;             ///< mean over clips of the clip RMS
  double rms_median_m = 0.0;           ///< median over clips of the clip RMS
  double rms_p90_m = 0.0;              ///< 90th percentile over clips of the clip RMS
  double gross_share = 0.0;            ///< gross frames over the in-view frames
  double false_confident_share = 0.0;  ///< over all frames with truth
  double out_of_view_share = 0.0;      ///< frames with the person out of view, of all
  double frames_to_lock_mean = 0.0;    ///< over clips that locked; -1 if none did
  int never_locked = 0;
  std::vector<GroupScore> groups;
};

/// The split's figures. Throws std::invalid_argument for no clips.
BenchmarkSummary summarize(const std::vector<ClipScore>& clips);

/// The q-quantile (0..1) of `values` by linear interpolation between order statistics; NaN
/// for none.
double quantile(std::vector<double> values, double q);

/// The distance bin a clip's distance falls in ("1.2-2 m", "2-3 m", "3-4 m").
std::string distance_group(double distance_m);

/// The report: a table per clip, the overall figures, the breakdown, and as the last line
/// "benchmark SPLIT: mean RMS X cm, median Y cm, p90 Z cm, gross G %, false-confident F % over
/// N clips".
std::string format_benchmark(const std::string& split, const std::vector<ClipScore>& clips,
                             const BenchmarkSummary& summary);
std::string summary_line(const std::string& split, const BenchmarkSummary& summary);
/// One CSV row per clip (header first), for plots.
std::string benchmark_csv(const std::vector<ClipScore>& clips);

}  // namespace hmc::pipeline
