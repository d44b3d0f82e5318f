#include "sim/fake_rig/pair_check.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "core/clock.h"

namespace hmc::sim {

namespace {

int64_t realtime_now_ns() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return int64_t{t.tv_sec} * 1'000'000'000 + t.tv_nsec;
}

bool equal(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

}  // namespace

PairChecker::PairChecker(const FakeRig& rig, PairCheckOptions options)
    : rig_(rig), options_(options) {}

int PairChecker::served_index(const std::vector<cv::Mat>& served, const cv::Mat& image) {
  for (std::size_t k = 0; k < served.size(); ++k) {
    if (equal(served[k], image)) return static_cast<int>(k);
  }
  return -1;
}

int64_t PairChecker::tick_of(int index, int64_t t_mono_ns, int64_t real_minus_mono_ns) const {
  const int64_t t0 = rig_.tick_time_ns(0);
  if (t0 < 0) return -1;
  const double period = static_cast<double>(rig_.tick_time_ns(1) - t0);
  const double estimate = static_cast<double>(t_mono_ns + real_minus_mono_ns - t0) / period;
  const auto n = static_cast<int64_t>(rig_.frames().left.size());
  int64_t tick = index + n * std::llround((estimate - index) / static_cast<double>(n));
  if (tick < 0) tick += n * ((-tick + n - 1) / n);
  return tick;
}

void PairChecker::score_side(int64_t t_ns, int64_t tick, int64_t real_minus_mono_ns, int side) {
  const int64_t t0 = rig_.tick_time_ns(0);
  const int64_t period = rig_.tick_time_ns(1) - t0;
  const double error = static_cast<double>(
      t_ns - (rig_.tick_time_ns(static_cast<uint64_t>(tick)) - real_minus_mono_ns));
  figures_.scored += 1;
  error_sum_ns_ += error;
  error_abs_sum_ns_ += std::abs(error);
  figures_.error_mean_us = error_sum_ns_ / static_cast<double>(figures_.scored) * 1e-3;
  figures_.error_mean_abs_us = error_abs_sum_ns_ / static_cast<double>(figures_.scored) * 1e-3;
  figures_.error_max_abs_us = std::max(figures_.error_max_abs_us, std::abs(error) * 1e-3);
  if (!have_previous_) return;
  const int64_t dt = t_ns - previous_t_ns_[side];
  if (dt <= 0) {
    figures_.non_monotonic += 1;
    return;
  }
  const int64_t periods = std::llround(static_cast<double>(dt) / static_cast<double>(period));
  if (std::llabs(dt - periods * period) > options_.spacing_margin_ns ||
      periods != tick - previous_tick_) {
    figures_.bad_spacing += 1;
  }
}

void PairChecker::add(const StereoFrame& frame) {
  figures_.pairs += 1;
  figures_.left_right_max_abs_us =
      std::max(figures_.left_right_max_abs_us,
               static_cast<double>(std::llabs(frame.t_left_ns - frame.t_right_ns)) * 1e-3);
  const int l = served_index(rig_.frames().left, frame.left);
  const int r = served_index(rig_.frames().right, frame.right);
  if (l < 0 || r < 0) {
    figures_.damaged += 1;
    return;
  }
  if (l != r) {
    figures_.mismatched += 1;
    return;
  }
  const int64_t real_minus_mono = realtime_now_ns() - monotonic_now_ns();
  const int64_t tick = tick_of(l, frame.t_left_ns, real_minus_mono);
  if (tick < 0) return;
  score_side(frame.t_left_ns, tick, real_minus_mono, 0);
  score_side(frame.t_right_ns, tick, real_minus_mono, 1);
  previous_t_ns_[0] = frame.t_left_ns;
  previous_t_ns_[1] = frame.t_right_ns;
  previous_tick_ = tick;
  have_previous_ = true;
}

}  // namespace hmc::sim
