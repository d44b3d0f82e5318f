// The oracle of issue 6: tells whether the tracker's error on a recording with truth comes from
// the body model, the likelihood or the search.
//
//   model floor  fit the 14-DOF state to each truth frame's joints (least squares through the
//                body model's forward kinematics, within the joint limits); the fit's residual is
//                the least error any tracker with this body model can reach (model/joint_fit.h).
//   likelihood   score the fitted truth state and the tracker's estimate with the tracker's own
//                likelihood on that frame (the same cue stages, pipeline/tracker/cue_stages.h,
//                plus the filter's upright prior).
//                Truth-fit scores higher: the likelihood knew better and the filter did not find
//                it (a search problem). Truth-fit scores lower: the likelihood prefers the wrong
//                pose (a likelihood or model problem).
//
// Offline diagnostics only: it reads truth, so nothing of it runs inside the tracker. Units:
// metres, radians, log-likelihood in the likelihood's units. Thread-safety: thread-compatible.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cues/combined/cue_likelihood.h"
#include "model/body_model.h"
#include "model/joint_fit.h"
#include "pf/core/estimate.h"
#include "pipeline/runtime/joint_rms.h"
#include "pipeline/tracker/tracker_config.h"

namespace hmc::pipeline {

/// One frame of the oracle.
struct OracleFrame {
  uint64_t seq = 0;
  /// The skin cues scored this frame with the person's learnt skin model (replayed adaptation).
  bool skin_adapted = false;
  model::JointFit truth_fit;
  bool has_estimate = false;
  model::State estimate = model::State::Zero();
  /// Mean over joints of the distance to truth, m: of the fit and of pose(estimate).
  double fit_error_m = 0.0;
  double estimate_error_m = 0.0;
  cues::CueTerms fit_terms;
  cues::CueTerms estimate_terms;
  /// The same under the torso+head part mask (the partitioned filters' first layer).
  double fit_torso_log_l = 0.0;
  double estimate_torso_log_l = 0.0;
  /// The best person region's median depth (NaN: none), and the depth in C of the chest (the
  /// shoulders' midpoint) of the truth fit and of the estimate, m: whether the region places the
  /// body in depth better than the estimate does.
  double person_distance_m = std::nan("");
  double fit_chest_depth_m = 0.0;
  double estimate_chest_depth_m = 0.0;
  /// The filter's upright prior (FilterConfig::upright_prior()) in log units, <= 0; the
  /// filter weights by fit_terms.log_likelihood + fit_prior, and so do the shares below.
  double fit_prior = 0.0;
  double estimate_prior = 0.0;
  /// For the truth fit's face skin point, left and right palm centres: the distance to the nearest
  /// triangulated skin blob of any size or motion, and to the nearest blob the 3d cue scores
  /// that part against (head candidates; hand candidates, the head's own blob not left out)
  /// (NaN: none), m. Large first: the blob is missing or misplaced; large
  /// second only: the labelling or the gates dropped it.
  std::array<double, 3> blob_gap_m{};
  std::array<double, 3> candidate_gap_m{};
  /// The scored head candidate nearest the truth fit's face skin point (model::Pose::face_skin),
  /// minus that point, W, m (NaN: none): the bias of the head measurement against the model.
  Eigen::Vector3d head_blob_offset_W = Eigen::Vector3d::Constant(std::nan(""));
  /// The skin distance image I_SD (cue sd) at the projected head, left and right palm centre
  /// of the truth fit and of the estimate, px.
  std::array<double, 3> skin_distance_fit_px{};
  std::array<double, 3> skin_distance_estimate_px{};
};

/// One frame's debugging detail, for the caller to write (hmc-oracle --dump-dir).
struct OracleDump {
  uint64_t seq = 0;
  /// Images by name: "skin_l", "skin_r", "motion" (the 3d cue's 8-bit masks, each only if the
  /// cue made it), "person" (the person regions, brighter by rank) and "depth" (their metric
  /// depth, nearer brighter, 8 m and none black), both only with the person stage on, and
  /// "left" (the processed left image, BGR, marked with the truth joints in yellow, the truth
  /// fit's head and palm centres in green, the triangulated skin blobs in magenta and the
  /// estimate's joints in red).
  std::vector<std::pair<std::string, cv::Mat>> images;
  /// Text lines, no newline: the person regions (px, m), the blobs of either image, the
  /// triangulated ones (W, m, m²) and the truth fit's head and palm centres (W, m).
  std::vector<std::string> lines;
};

struct OracleReport {
  std::string recording;
  /// The tracker adapts its skin model to the person while tracking (cues.skin_adapt). With the
  /// run's statuses (TrackedPoses::tracking) the oracle replays that adaptation from the
  /// estimate's head, as the tracker learnt it; without them it scores both states with the
  /// generic model, so its skin terms are not the ones the tracker weighed.
  bool skin_adaptation_replayed = false;
  bool skin_adaptation_not_replayed = false;
  /// The fit's residual (the model floor) and the estimate's error, per joint.
  RmsReport floor;
  RmsReport estimate;
  int frames = 0;
  int frames_with_estimate = 0;
  /// The poses given (TrackedPoses::states); those of frames_with_estimate were scored, the
  /// others are of frames without finite truth or skipped as damaged.
  int poses = 0;
  /// Frames where log l(truth fit) > log l(estimate) (cues and the upright prior, as the filter
  /// weights): the search missed a better pose.
  int truth_fit_higher = 0;
  /// Frames where log l(truth fit) <= log l(estimate): the likelihood prefers the estimate.
  int truth_fit_lower = 0;
  /// The same restricted to frames whose estimate is more than `bad_margin_m` worse than the fit.
  double bad_margin_m = 0.10;
  int bad_frames = 0;
  int bad_truth_fit_higher = 0;
  /// Mean over frames with an estimate of the per-cue distance D, fit and estimate (bad frames).
  std::array<double, cues::kCueCount> fit_distance_bad{};
  std::array<double, cues::kCueCount> estimate_distance_bad{};
  /// Medians over frames of OracleFrame::blob_gap_m and candidate_gap_m (head, hand l, hand r).
  std::array<double, 3> median_blob_gap_m{};
  std::array<double, 3> median_candidate_gap_m{};
  /// Means over frames of OracleFrame::skin_distance_fit_px and skin_distance_estimate_px.
  std::array<double, 3> mean_skin_distance_fit_px{};
  std::array<double, 3> mean_skin_distance_estimate_px{};
  std::vector<OracleFrame> per_frame;
  /// The frame run_oracle was asked to dump, if the recording has it with truth and the 3d cue
  /// is on.
  std::optional<OracleDump> dump;
};

/// A tracker run's poses: the state per seq, and the seqs whose status was "tracking" or "lost".
struct TrackedPoses {
  std::map<uint64_t, model::State> states;
  std::set<uint64_t> tracking;
  std::set<uint64_t> lost;
  /// The file read and each seq's line in it, for messages (empty for poses made in memory).
  std::filesystem::path file;
  std::map<uint64_t, int> lines;
  /// The status of frame `seq`: searching unless it is in `tracking` or `lost`.
  pf::TrackStatus status(uint64_t seq) const;
};

/// Poses of a tracker run (poses.jsonl, read by read_poses: seq and state needed, a missing
/// status is searching). Throws std::runtime_error naming the file and line as read_poses does,
/// and naming the file for one without a pose (an empty file compares nothing).
TrackedPoses read_tracked_poses(const std::filesystem::path& poses_jsonl);

/// A frame run_oracle cannot dump (not in the recording, without finite truth, the 3d cue off):
/// the caller's option is at fault, not an input file.
class OracleDumpError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs the oracle over a recording with truth.csv: the tracker's cue stages on every frame
/// (serially, in order, as the tracker sees them), the truth fit, and, for frames in
/// `estimates` (may be empty: floor only), both scores. With cues.skin_adapt on and
/// `estimates.tracking` not empty, the skin model is adapted as the tracker adapted it: learnt
/// from the estimate's head on its tracking frames and forgotten on its lost ones, each frame's
/// chroma used run.max_in_flight frames later and only while that frame was tracking. Frames
/// whose truth has no finite joint are not scored. Throws std::runtime_error for a recording
/// without truth or without a finite truth row of its frames (require_scorable_truth), for
/// `estimates` with a seq the recording does not have (another recording's poses) or with none
/// of a scored frame, and config::ConfigError for a bad config. With `dump_seq` set, that
/// frame's masks, marked image and blob list are in OracleReport::dump, and OracleDumpError is
/// thrown if it cannot be. It prints and writes nothing itself.
OracleReport run_oracle(const TrackerConfig& config, const std::filesystem::path& config_dir,
                        const std::filesystem::path& recording, const TrackedPoses& estimates,
                        std::optional<uint64_t> dump_seq = std::nullopt);

/// The report as text (per joint floor and estimate RMS, the shares, the per-cue distances).
std::string format_oracle_report(const OracleReport& report);

}  // namespace hmc::pipeline
