#include "pipeline/eval/metrics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pipeline/runtime/joint_rms.h"

namespace hmc::pipeline {

namespace {

bool has_finite_joint(const drivers::TruthRow& t) {
  return std::any_of(t.joints_W.begin(), t.joints_W.end(),
                     [](const Eigen::Vector3d& p) { return p.array().isFinite().any(); });
}

}  // namespace

std::size_t scorable_truth_rows(const std::vector<drivers::TruthRow>& truth,
                                const std::vector<drivers::FrameRow>& frames) {
  std::size_t n = 0;
  for (const drivers::TruthRow& t : truth) {
    const auto frame =
        std::lower_bound(frames.begin(), frames.end(), t.seq,
                         [](const drivers::FrameRow& f, uint64_t seq) { return f.seq < seq; });
    if (has_finite_joint(t) && frame != frames.end() && frame->seq == t.seq) ++n;
  }
  return n;
}

void require_scorable_truth(const std::vector<drivers::TruthRow>& truth,
                            const std::vector<drivers::FrameRow>& frames,
                            const std::filesystem::path& truth_file) {
  if (scorable_truth_rows(truth, frames) > 0) return;
  const auto finite = std::count_if(truth.begin(), truth.end(), has_finite_joint);
  const std::string seqs = frames.empty()
                               ? std::string("none")
                               : fmt::format("{}..{}", frames.front().seq, frames.back().seq);
  const std::string what = finite == 0
                               ? fmt::format("no finite truth rows (all {} rows NaN)", truth.size())
                               : fmt::format(
                                     "none of its {} finite truth rows is of a frame of frames.csv "
                                     "(seqs {})",
                                     finite, seqs);
  throw std::runtime_error(fmt::format(
      "{}: {}, so nothing can be scored; give the recording the truth of its own frames "
      "(hmc-synth writes it)",
      truth_file.string(), what));
}

RunMetrics score_run(const RunResult& run) {
  RunMetrics m;
  const int n = static_cast<int>(run.frames.size());
  int tracked = 0;
  for (int i = 0; i < n; ++i) {
    if (run.frames[i].status == pf::TrackStatus::kTracking) {
      if (m.frames_to_lock < 0) m.frames_to_lock = i;
      ++tracked;
    }
  }
  m.tracked_share = n > 0 ? static_cast<double>(tracked) / n : 0.0;

  // Losses and recoveries after the first lock.
  int lost_at = -1;
  double recovery_sum = 0.0;
  for (int i = std::max(m.frames_to_lock, 0) + 1; m.frames_to_lock >= 0 && i < n; ++i) {
    const bool tracking = run.frames[i].status == pf::TrackStatus::kTracking;
    const bool was_tracking = run.frames[i - 1].status == pf::TrackStatus::kTracking;
    if (was_tracking && !tracking) lost_at = i;
    if (!was_tracking && tracking && lost_at >= 0) {
      recovery_sum += i - lost_at;
      ++m.recoveries;
      lost_at = -1;
    }
  }
  if (lost_at >= 0) m.unrecovered = 1;
  m.mean_recovery_frames = m.recoveries > 0 ? recovery_sum / m.recoveries : 0.0;

  // The same per-joint scoring as the tracker's summary, over the frames from the first lock.
  pipeline::JointRmsAccumulator rms;
  bool any_truth = false;
  for (int i = 0; i < n; ++i) {
    const FrameResult& f = run.frames[i];
    any_truth |= f.has_truth;
    if (!f.has_truth || m.frames_to_lock < 0 || i < m.frames_to_lock) continue;
    rms.add(f.estimate, f.truth);
  }
  if (!any_truth) {
    throw std::invalid_argument(
        "score_run: no frame of the run has ground truth; evaluate on recordings with "
        "truth.csv (e.g. made by hmc-synth)");
  }
  m.scored_frames = static_cast<int>(rms.frames());
  if (m.scored_frames > 0) {
    const pipeline::RmsReport report = rms.report();
    for (int j = 0; j < kJointCount; ++j) m.rms_joint_m[j] = report.joints[j].rms_m;
    m.rms_m = report.mean_rms_m;
    m.rms_xyz_m = Eigen::Vector3d(report.mean_axis_rms_m.data());
  } else {
    // Never locked: the estimate was never trusted, so the error is undefined, not zero.
    m.rms_m = std::nan("");
    m.rms_xyz_m.setConstant(std::nan(""));
    m.rms_joint_m.fill(std::nan(""));
  }
  if (run.wall_seconds > 0.0) {
    m.fps = n / run.wall_seconds;
    m.ms_per_frame = n > 0 ? 1e3 * run.wall_seconds / n : 0.0;
  }
  return m;
}

CellMetrics aggregate(const std::vector<RunResult>& runs, const std::vector<RunMetrics>& metrics) {
  if (runs.size() != metrics.size() || runs.empty()) {
    throw std::invalid_argument("aggregate: need one RunMetrics per run and at least one run");
  }
  CellMetrics c;
  c.runs = static_cast<int>(runs.size());
  const size_t frames = runs[0].frames.size();
  for (const RunResult& r : runs) {
    if (r.frames.size() != frames) {
      throw std::invalid_argument("aggregate: runs of one cell cover different frame counts (" +
                                  std::to_string(frames) + " vs " +
                                  std::to_string(r.frames.size()) + ")");
    }
    for (size_t i = 0; i < frames; ++i) {
      if (r.frames[i].seq != runs[0].frames[i].seq) {
        throw std::invalid_argument("aggregate: runs of one cell are over different frames");
      }
    }
  }

  int locked = 0, recoveries = 0, rms_runs = 0;
  double lock_sum = 0.0, recovery_sum = 0.0;
  for (const RunMetrics& m : metrics) {
    if (!std::isnan(m.rms_m)) {
      ++rms_runs;
      c.rms_mean_m += m.rms_m;
      c.rms_xyz_mean_m += m.rms_xyz_m;
      for (int j = 0; j < kJointCount; ++j) c.rms_joint_mean_m[j] += m.rms_joint_m[j];
    }
    c.tracked_share_mean += m.tracked_share / c.runs;
    if (m.frames_to_lock >= 0) {
      ++locked;
      lock_sum += m.frames_to_lock;
    }
    recoveries += m.recoveries;
    recovery_sum += m.mean_recovery_frames * m.recoveries;
    c.fps_mean += m.fps / c.runs;
    c.ms_per_frame_mean += m.ms_per_frame / c.runs;
  }
  c.runs_never_locked = c.runs - locked;
  c.frames_to_lock_mean = locked > 0 ? lock_sum / locked : -1.0;
  c.mean_recovery_frames = recoveries > 0 ? recovery_sum / recoveries : 0.0;
  if (rms_runs == 0) {
    c.rms_mean_m = c.rms_std_m = std::nan("");
    c.rms_xyz_mean_m.setConstant(std::nan(""));
    c.rms_joint_mean_m.fill(std::nan(""));
  } else {
    c.rms_mean_m /= rms_runs;
    c.rms_xyz_mean_m /= rms_runs;
    for (double& v : c.rms_joint_mean_m) v /= rms_runs;
    double ss = 0.0;
    for (const RunMetrics& m : metrics) {
      if (!std::isnan(m.rms_m)) ss += (m.rms_m - c.rms_mean_m) * (m.rms_m - c.rms_mean_m);
    }
    c.rms_std_m = rms_runs > 1 ? std::sqrt(ss / (rms_runs - 1)) : 0.0;
  }

  // Dispersion over the frames every run scored (from the latest first lock on).
  int first = 0;
  for (const RunMetrics& m : metrics) {
    if (m.frames_to_lock < 0) return c;  // some run never locked: no common frames
    first = std::max(first, m.frames_to_lock);
  }
  double var_sum = 0.0;
  int var_count = 0;
  for (size_t i = first; i < frames && c.runs > 1; ++i) {
    if (!runs[0].frames[i].has_truth) continue;
    for (int j = 0; j < kJointCount; ++j) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const RunResult& r : runs) mean += r.frames[i].estimate[j];
      mean /= c.runs;
      double var = 0.0;
      for (const RunResult& r : runs) var += (r.frames[i].estimate[j] - mean).squaredNorm();
      var_sum += var / c.runs;
      ++var_count;
    }
  }
  c.dispersion_m = var_count > 0 ? std::sqrt(var_sum / var_count) : 0.0;
  return c;
}

}  // namespace hmc::pipeline
