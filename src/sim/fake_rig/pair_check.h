// Scores the stereo pairs a receiver delivers from a FakeRig against what the rig served:
// both sides of a pair from the same served frame, no damaged image, timestamps that increase
// by whole frame periods, and how far each timestamp (host monotonic clock) is from the true
// moment of its tick (FakeRig::tick_time_ns). For a free-running rig whose served frames are
// distinct (make_test_pattern_frames) and a receiver that delivers their pixels unchanged
// (RGB8 or BGR8 cameras).
//
// A served frame names its tick only modulo the number of served frames; the tick is the one
// of that residue nearest the pair's timestamp, so mapping errors are scored correctly while
// they stay below half the loop of served frames.
//
// Thread-safety: one thread calls add().
#pragma once

#include <cstdint>
#include <vector>

#include "core/stereo_frame.h"
#include "sim/fake_rig/fake_rig.h"

namespace hmc::sim {

struct PairCheckOptions {
  /// Largest departure of the spacing of consecutive pairs from a whole number of frame
  /// periods, ns.
  int64_t spacing_margin_ns = 3'000'000;
};

struct PairCheckFigures {
  uint64_t pairs = 0;
  uint64_t mismatched = 0;     ///< left and right from different served frames
  uint64_t damaged = 0;        ///< pairs with a side equal to no served frame
  uint64_t non_monotonic = 0;  ///< sides whose timestamp is not after the previous pair's
  /// Sides whose spacing from the previous pair is off a whole number of periods by more
  /// than the margin, or disagrees with how many ticks apart the served frames are.
  uint64_t bad_spacing = 0;
  uint64_t scored = 0;                 ///< sides scored against their true tick time
  double error_mean_us = 0.0;          ///< mean of timestamp - true tick time, us
  double error_mean_abs_us = 0.0;      ///< mean of |timestamp - true tick time|, us
  double error_max_abs_us = 0.0;       ///< largest |timestamp - true tick time|, us
  double left_right_max_abs_us = 0.0;  ///< largest |t_left - t_right| of a pair, us
};

class PairChecker {
 public:
  /// `rig` must outlive the checker.
  explicit PairChecker(const FakeRig& rig, PairCheckOptions options = {});
  /// Scores one delivered pair.
  void add(const StereoFrame& frame);
  const PairCheckFigures& figures() const { return figures_; }

 private:
  /// The served frame `image` equals, or -1.
  static int served_index(const std::vector<cv::Mat>& served, const cv::Mat& image);
  /// The tick (FillInfo::frame) of served index `index` nearest host time `t_mono_ns`; -1
  /// before the rig's first tick.
  int64_t tick_of(int index, int64_t t_mono_ns, int64_t real_minus_mono_ns) const;
  void score_side(int64_t t_ns, int64_t tick, int64_t real_minus_mono_ns, int side);

  const FakeRig& rig_;
  PairCheckOptions options_;
  PairCheckFigures figures_;
  double error_sum_ns_ = 0.0;
  double error_abs_sum_ns_ = 0.0;
  bool have_previous_ = false;
  int64_t previous_t_ns_[2] = {0, 0};
  int64_t previous_tick_ = -1;
};

}  // namespace hmc::sim
