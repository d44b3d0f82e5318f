// Rounding to the nearest integer, halfway cases away from zero: std::lround's results without
// its libm call, which the per-particle cues pay for at every sample they look up in an image.
// Thread-safety: pure functions.
#pragma once

#include <cmath>
#include <limits>

namespace hmc {

/// The nearest integer to `x`, halves away from zero (std::lround for |x| < 1e9); INT_MIN for
/// NaN and |x| >= 1e9, which every pixel bounds check rejects.
inline int round_to_int(double x) {
  if (!(std::abs(x) < 1e9)) return std::numeric_limits<int>::min();
  const int whole = static_cast<int>(x);  // towards zero
  // Exact: a double's fractional part is representable.
  const double fraction = x - whole;
  return whole + int{fraction >= 0.5} - int{fraction <= -0.5};
}

}  // namespace hmc
