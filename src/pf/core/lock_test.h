// The likelihood lock test (issue 26, item 7): whether a filter's estimates say it has locked
// on the person or lost it, from their weighted mean log-likelihood and position spread. It
// lives outside the filters: the pipeline's track monitor owns one and gives the filter its
// status each step (StepContext::status), so the lock/lost decision is made in one place.
//
// A frame may lock at once when its mean log-likelihood reaches lock_log_likelihood with a
// position spread within lock_spread_m; otherwise lock_frames consecutive frames with that
// spread, a log-likelihood at or above lost_log_likelihood and not more than lock_z running
// standard deviations below the running mean lock it (the running mean and deviation are over
// the last ~likelihood_window_frames frames that were not bad), so how well the body shape can
// fit a person and scene does not decide locking. A tracking frame is bad when its spread
// exceeds lost_spread_m, or its log-likelihood is below lost_log_likelihood and more than lost_z
// running deviations below the running mean; lost_frames consecutive bad frames lose the track.
// Every status change restarts the statistics: the pipeline scores a tracking filter with more
// terms than a searching one (cues::ScoringMode), so one status' log-likelihoods say nothing
// about the other's.
//
// Thread-safety: thread-compatible (one update at a time).
#pragma once

#include "core/config.h"
#include "pf/core/estimate.h"
#include "pf/core/track_status.h"

namespace hmc::pf {

struct LockTestConfig {
  /// Weighted mean log-likelihood at or above which a frame may lock at once, log-units.
  double lock_log_likelihood = -2.0;
  /// Position spread at or below which a frame may lock, m.
  double lock_spread_m = 0.15;
  /// Weighted mean log-likelihood floor of a relative lock, and below which a frame that is
  /// also lost_z deviations under the running mean counts as bad, log-units.
  double lost_log_likelihood = -8.0;
  /// Position spread above which a frame counts as bad, m.
  double lost_spread_m = 0.5;
  /// Consecutive bad frames after which a tracking filter is lost, frames.
  int lost_frames = 5;
  /// Consecutive lock-worthy frames of a relative lock, frames.
  int lock_frames = 3;
  /// Memory of the running log-likelihood mean and deviation, frames.
  int likelihood_window_frames = 30;
  /// Smallest running deviation used, log-units.
  double likelihood_min_sd = 0.5;
  /// A frame's log-likelihood counts as bad only once the running statistics hold this many
  /// frames; until then every finite frame joins them. Just after a lock they hold one frame,
  /// and a lock on an unusually likely frame had every later frame judged bad (and kept out
  /// of the statistics) until the track was lost, frames.
  int likelihood_min_frames = 5;
  /// How far below the running mean a relative lock may be, running deviations.
  double lock_z = 1.0;
  /// How far below the running mean a bad frame is, running deviations.
  double lost_z = 3.0;

  template <typename Archive>
  void serialize(Archive& a) {
    a("lock_log_likelihood", lock_log_likelihood, config::Range{-1e9, 1e9});
    a("lock_spread_m", lock_spread_m, config::Range{0.0, 100.0});
    a("lost_log_likelihood", lost_log_likelihood, config::Range{-1e9, 1e9});
    a("lost_spread_m", lost_spread_m, config::Range{0.0, 100.0});
    a("lost_frames", lost_frames, config::Range{1, 10000});
    a("lock_frames", lock_frames, config::Range{1, 10000});
    a("likelihood_window_frames", likelihood_window_frames, config::Range{1, 100000});
    a("likelihood_min_sd", likelihood_min_sd, config::Range{1e-6, 1e6});
    a("likelihood_min_frames", likelihood_min_frames, config::Range{1, 100000});
    a("lock_z", lock_z, config::Range{0.0, 100.0});
    a("lost_z", lost_z, config::Range{0.0, 100.0});
  }
  /// Throws config::ConfigError naming the fields of an empty range.
  void validate() const;
};

class LockTest {
 public:
  /// Throws config::ConfigError for an invalid config.
  explicit LockTest(const LockTestConfig& config = {});

  /// Judges the estimate of the step just taken; returns the status after it.
  TrackStatus update(const Estimate& e);
  /// Evidence from elsewhere (the estimate is on no person) says a tracking filter follows
  /// something else: the status becomes lost. No effect unless tracking.
  void declare_lost();

  TrackStatus status() const { return status_; }
  const LockTestConfig& config() const { return config_; }

 private:
  /// A status change: both frame counters and the statistics start again.
  void enter_status(TrackStatus status);

  LockTestConfig config_;
  TrackStatus status_ = TrackStatus::kSearching;
  int bad_frames_ = 0;
  // Consecutive lock-worthy frames, and the running mean and variance of the frames' mean
  // log-likelihood (log-units, log-units^2) over the frames that were not bad.
  int good_frames_ = 0;
  int ll_frames_ = 0;
  double ll_mean_ = 0.0;
  double ll_var_ = 0.0;
};

}  // namespace hmc::pf
