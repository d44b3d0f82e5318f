#include "pipeline/runtime/percentiles.h"

#include <algorithm>
#include <cmath>

namespace hmc::pipeline {

int DurationHistogram::bin_of(int64_t ns) {
  const double v = static_cast<double>(ns);
  if (v <= kMinNs) return 0;
  const int bin = static_cast<int>(std::log(v / kMinNs) / std::log(kBinRatio)) + 1;
  return std::min(bin, kBins - 1);
}

double DurationHistogram::centre_of(int bin) {
  if (bin == 0) return kMinNs;
  // Bin b >= 1 holds (kMinNs * r^(b-1), kMinNs * r^b]; its geometric centre:
  return kMinNs * std::pow(kBinRatio, static_cast<double>(bin) - 0.5);
}

void DurationHistogram::add(int64_t duration_ns) {
  const int64_t v = std::max<int64_t>(duration_ns, 0);
  ++bins_[bin_of(v)];
  if (count_ == 0) {
    min_ = max_ = v;
  } else {
    min_ = std::min(min_, v);
    max_ = std::max(max_, v);
  }
  ++count_;
  sum_ += static_cast<double>(v);
}

void DurationHistogram::clear() {
  bins_.fill(0);
  count_ = 0;
  min_ = max_ = 0;
  sum_ = 0.0;
}

double DurationHistogram::percentile_ns(double p) const {
  if (count_ == 0) return 0.0;
  const double clamped = std::clamp(p, 0.0, 100.0);
  const int64_t rank =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil(clamped / 100.0 * count_ - 1e-9)));
  int64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[b];
    if (seen >= rank) {
      return std::clamp(centre_of(b), static_cast<double>(min_), static_cast<double>(max_));
    }
  }
  return static_cast<double>(max_);
}

}  // namespace hmc::pipeline
