// Scoring of tracker runs against ground truth, as in the paper's evaluation (section V-A):
// per-joint Euclidean error, RMS over frames, averaged over joints and split into X, Y, Z;
// estimator dispersion over repeated seeded runs; lock and recovery times.
// Units: metres, frames, seconds. Thread-safety: plain functions on caller data.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include "drivers/recording/frames_csv.h"
#include "drivers/recording/truth_csv.h"
#include "model/body_model.h"
#include "pf/core/track_status.h"

namespace hmc::pipeline {

/// The scored joints, in the order and with the names of DESIGN.md ("Outputs").
inline constexpr int kJointCount = model::kJointCount;
inline constexpr const auto& kJointNames = model::kJointNames;

using Joints = std::array<Eigen::Vector3d, kJointCount>;

/// One processed frame of one run.
struct FrameResult {
  int64_t seq = 0;
  pf::TrackStatus status = pf::TrackStatus::kSearching;
  Joints estimate{};  ///< estimated joints in W, m
  bool has_truth = false;
  Joints truth{};  ///< ground-truth joints in W, m (valid when has_truth)
  /// The person is in the left camera's view (mark_out_of_view); false: not scored for error.
  bool in_view = true;
};

/// Everything one run of the tracker over one recording yields.
struct RunResult {
  std::vector<FrameResult> frames;
  double wall_seconds = 0.0;  ///< processing time of the whole run, s
  int64_t likelihood_evaluations = 0;
};

struct RunMetrics {
  /// Mean over joints of each joint's RMS error over the scored frames, m.
  double rms_m = 0.0;
  /// The same with only the X, Y or Z error component, m.
  Eigen::Vector3d rms_xyz_m = Eigen::Vector3d::Zero();
  std::array<double, kJointCount> rms_joint_m{};
  /// Frames scored: those with truth from the first lock on (before the first lock the filter
  /// is still searching and has no estimate worth scoring; that time is in frames_to_lock).
  int scored_frames = 0;
  /// Share of all frames whose status is tracking, in [0, 1].
  double tracked_share = 0.0;
  /// Frames before the first `tracking` frame; -1 if the run never locked.
  int frames_to_lock = -1;
  /// Number of losses (tracking -> searching/lost) followed by a re-lock, and the mean number
  /// of frames those recoveries took; losses never recovered are counted in `unrecovered`.
  int recoveries = 0;
  double mean_recovery_frames = 0.0;
  int unrecovered = 0;
  double fps = 0.0;           ///< frames processed per second of wall time
  double ms_per_frame = 0.0;  ///< wall time per frame, ms
};

/// Scores one run. Throws std::invalid_argument if no frame has truth.
RunMetrics score_run(const RunResult& run);

/// The truth rows that can be scored: those with a finite coordinate whose seq is a frame of
/// `frames` (a row all NaN has every joint out of view).
std::size_t scorable_truth_rows(const std::vector<drivers::TruthRow>& truth,
                                const std::vector<drivers::FrameRow>& frames);

/// Throws std::runtime_error naming `truth_file` when scorable_truth_rows is 0 (a truth.csv all
/// NaN, or of other seqs: shifted, or another recording's), which would score nothing.
void require_scorable_truth(const std::vector<drivers::TruthRow>& truth,
                            const std::vector<drivers::FrameRow>& frames,
                            const std::filesystem::path& truth_file);

/// Metrics of one grid cell: R seeded runs of the same configuration on the same recording.
struct CellMetrics {
  int runs = 0;
  double rms_mean_m = 0.0;  ///< mean over runs of RunMetrics::rms_m
  double rms_std_m = 0.0;   ///< sample standard deviation over runs (0 for one run)
  Eigen::Vector3d rms_xyz_mean_m = Eigen::Vector3d::Zero();
  std::array<double, kJointCount> rms_joint_mean_m{};
  /// Estimator dispersion: square root of the variance of the estimated joint positions over
  /// the runs (sum over X, Y, Z; population variance), averaged over joints and the frames
  /// every run scored, m. Zero for one run.
  double dispersion_m = 0.0;
  double tracked_share_mean = 0.0;
  double frames_to_lock_mean = 0.0;  ///< over runs that locked; -1 if none did
  int runs_never_locked = 0;
  double mean_recovery_frames = 0.0;  ///< over all recoveries of all runs
  double fps_mean = 0.0;
  double ms_per_frame_mean = 0.0;
};

/// Aggregates runs of one cell. `runs[i]` and `metrics[i]` belong together; all runs must be
/// over the same recording (same seq sequence), or std::invalid_argument is thrown.
CellMetrics aggregate(const std::vector<RunResult>& runs, const std::vector<RunMetrics>& metrics);

}  // namespace hmc::pipeline
