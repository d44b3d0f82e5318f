// Latency distribution of a stream of durations with constant memory: a histogram of
// logarithmic bins (relative width kBinRatio - 1), so percentiles are exact to within half a
// bin (0.25 %) from 1 us to 100 s, and recording a sample never allocates.
// Percentiles use the nearest-rank definition: the smallest recorded value v such that at least
// p % of the samples are <= v (reported as the bin's centre, clamped to the exact min and max).
// Units: nanoseconds in, nanoseconds or milliseconds out.
// Thread-safety: thread-compatible (one writer; readers only when the writer is idle).
#pragma once

#include <array>
#include <cstdint>

namespace hmc::pipeline {

class DurationHistogram {
 public:
  static constexpr double kMinNs = 1e3;       ///< values below share the first bin
  static constexpr double kMaxNs = 1e11;      ///< values above share the last bin
  static constexpr double kBinRatio = 1.005;  ///< upper / lower edge of one bin
  static constexpr int kBins = 3700;          ///< covers kMinNs..kMaxNs at kBinRatio

  /// Records one duration, ns; negative values count as 0.
  void add(int64_t duration_ns);
  void clear();

  int64_t count() const { return count_; }
  /// Nearest-rank percentile, p in (0, 100], ns; 0 when empty.
  double percentile_ns(double p) const;
  double percentile_ms(double p) const { return percentile_ns(p) * 1e-6; }
  double min_ns() const { return count_ ? static_cast<double>(min_) : 0.0; }
  double max_ns() const { return count_ ? static_cast<double>(max_) : 0.0; }
  double mean_ns() const { return count_ ? sum_ / static_cast<double>(count_) : 0.0; }

 private:
  static int bin_of(int64_t ns);
  static double centre_of(int bin);

  std::array<uint32_t, kBins> bins_{};
  int64_t count_ = 0;
  int64_t min_ = 0;
  int64_t max_ = 0;
  double sum_ = 0.0;
};

}  // namespace hmc::pipeline
