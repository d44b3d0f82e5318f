#include "pf/core/lock_test.h"

#include <algorithm>
#include <cmath>

namespace hmc::pf {

void LockTestConfig::validate() const {
  if (lost_spread_m < lock_spread_m) {
    throw config::ConfigError("lost_spread_m must be at least lock_spread_m");
  }
  if (lost_log_likelihood > lock_log_likelihood) {
    throw config::ConfigError("lost_log_likelihood must not exceed lock_log_likelihood");
  }
}

LockTest::LockTest(const LockTestConfig& config) : config_(config) { config_.validate(); }

void LockTest::declare_lost() {
  if (status_ == TrackStatus::kTracking) enter_status(TrackStatus::kLost);
}

void LockTest::enter_status(TrackStatus status) {
  status_ = status;
  bad_frames_ = 0;
  good_frames_ = 0;
  ll_frames_ = 0;
  ll_mean_ = 0.0;
  ll_var_ = 0.0;
}

TrackStatus LockTest::update(const Estimate& e) {
  const LockTestConfig& c = config_;
  const double ll = e.mean_log_likelihood;
  const bool finite = std::isfinite(ll);
  // Deviation from the running distribution, in running deviations.
  const double sd = std::max(std::sqrt(ll_var_), c.likelihood_min_sd);
  const bool have_stats = ll_frames_ > 0;
  const double z = finite && have_stats ? (ll - ll_mean_) / sd : 0.0;
  const bool tight = e.position_spread <= c.lock_spread_m;
  const bool lock_now = finite && tight && ll >= c.lock_log_likelihood;
  const bool lock_worthy =
      lock_now || (finite && tight && ll >= c.lost_log_likelihood && have_stats && z >= -c.lock_z);
  const bool judged = ll_frames_ >= c.likelihood_min_frames;
  const bool bad = !finite || e.position_spread > c.lost_spread_m ||
                   (ll < c.lost_log_likelihood && judged && z < -c.lost_z);
  if (finite && !bad) {
    // Exponentially weighted, the first frames averaged evenly.
    ++ll_frames_;
    const double alpha = 1.0 / std::min(ll_frames_, c.likelihood_window_frames);
    const double d = ll - ll_mean_;
    ll_mean_ += alpha * d;
    ll_var_ = (1.0 - alpha) * (ll_var_ + alpha * d * d);
  }
  if (status_ == TrackStatus::kTracking) {
    bad_frames_ = bad ? bad_frames_ + 1 : 0;
    if (bad_frames_ >= c.lost_frames) enter_status(TrackStatus::kLost);
  } else {
    good_frames_ = lock_worthy ? good_frames_ + 1 : 0;
    if (lock_now || good_frames_ >= c.lock_frames) enter_status(TrackStatus::kTracking);
  }
  return status_;
}

}  // namespace hmc::pf
