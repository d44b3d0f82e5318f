#include "core/rounding.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace hmc {
namespace {

// round_to_int is std::lround wherever the pixels are: halves, their neighbours one ulp either
// side, negative values, zeros, and floats (the cues round float pixel positions).
TEST(RoundToInt, IsLroundOnHalvesTheirNeighboursAndRandomValues) {
  for (int i = -1000; i <= 1000; ++i) {
    for (const double base : {i + 0.5, i - 0.5, double(i), i + 0.25, i + 0.75}) {
      for (const double x : {base, std::nextafter(base, -1e9), std::nextafter(base, 1e9)}) {
        ASSERT_EQ(round_to_int(x), std::lround(x)) << x;
        const float xf = static_cast<float>(x);
        ASSERT_EQ(round_to_int(xf), std::lround(xf)) << xf;
      }
    }
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> wide(-5e8, 5e8), narrow(-700.0, 700.0);
  for (int i = 0; i < 200000; ++i) {
    const double x = (i % 2 != 0) ? wide(rng) : narrow(rng);
    ASSERT_EQ(round_to_int(x), std::lround(x)) << x;
  }
  EXPECT_EQ(round_to_int(-0.0), 0);
  EXPECT_EQ(round_to_int(0.49999999999999994), 0);  // x + 0.5 would round up to 1
  EXPECT_EQ(round_to_int(-0.49999999999999994), 0);
}

TEST(RoundToInt, GivesIntMinOutsideTheRangeAndForNan) {
  constexpr int kOff = std::numeric_limits<int>::min();
  EXPECT_EQ(round_to_int(std::numeric_limits<double>::quiet_NaN()), kOff);
  EXPECT_EQ(round_to_int(std::numeric_limits<double>::infinity()), kOff);
  EXPECT_EQ(round_to_int(-std::numeric_limits<double>::infinity()), kOff);
  EXPECT_EQ(round_to_int(1e9), kOff);
  EXPECT_EQ(round_to_int(-3e12), kOff);
  EXPECT_EQ(round_to_int(999999999.4), 999999999);
}

}  // namespace
}  // namespace hmc
