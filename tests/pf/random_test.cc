#include "pf/core/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace hmc::pf {
namespace {

// Known-answer vectors of Random123 (kat_vectors, philox4x32 10 rounds).
TEST(Philox, MatchesRandom123KnownAnswers) {
  EXPECT_EQ(philox4x32({0, 0, 0, 0}, {0, 0}),
            (std::array<std::uint32_t, 4>{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}));
  EXPECT_EQ(
      philox4x32({0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}, {0xffffffffu, 0xffffffffu}),
      (std::array<std::uint32_t, 4>{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}));
  EXPECT_EQ(
      philox4x32({0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}, {0xa4093822u, 0x299f31d0u}),
      (std::array<std::uint32_t, 4>{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}));
}

TEST(RandomStream, SameKeyGivesSameSequence) {
  RandomStream a(7, 3, 11, 2), b(7, 3, 11, 2);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(a.next_u32(), b.next_u32()) << "draw " << k;
}

TEST(RandomStream, EveryKeyFieldChangesTheStream) {
  auto first = [](std::uint64_t seed, std::uint64_t frame, std::uint32_t particle,
                  std::uint32_t stage) {
    return RandomStream(seed, frame, particle, stage).next_u64();
  };
  std::set<std::uint64_t> seen{
      first(1, 1, 1, 1),           first(2, 1, 1, 1),          first(1, 2, 1, 1), first(1, 1, 2, 1),
      first(1, 1, 1, 2),           first(1, 1ULL << 33, 1, 1),  // the frame's high half counts
      first(1, kPopulation, 1, 1), first(1, 1, kPopulation, 1)};
  EXPECT_EQ(seen.size(), 8u);
}

TEST(RandomStream, UniformsHaveTheMomentsOfU01) {
  RandomStream rng(42, 0, 0, 0);
  constexpr int kN = 200000;
  double sum = 0.0, sum_sq = 0.0;
  for (int k = 0; k < kN; ++k) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double v = rng.uniform_open();
    ASSERT_GT(v, 0.0);
    ASSERT_LT(v, 1.0);
    sum += u;
    sum_sq += u * u;
  }
  // Mean 1/2 with standard error sqrt(1/12 / N) ~ 6.5e-4; 5 sigma.
  EXPECT_NEAR(sum / kN, 0.5, 5 * std::sqrt(1.0 / 12.0 / kN));
  // E[u^2] = 1/3, Var[u^2] = 1/5 - 1/9 = 4/45.
  EXPECT_NEAR(sum_sq / kN, 1.0 / 3.0, 5 * std::sqrt(4.0 / 45.0 / kN));
}

TEST(RandomStream, NormalsHaveUnitVarianceAndGaussianTails) {
  RandomStream rng(5, 9, 1, 1);
  constexpr int kN = 200000;
  double sum = 0.0, sum_sq = 0.0;
  int beyond_2 = 0;
  for (int k = 0; k < kN; ++k) {
    const double z = rng.normal();
    sum += z;
    sum_sq += z * z;
    beyond_2 += std::abs(z) > 2.0;
  }
  EXPECT_NEAR(sum / kN, 0.0, 5 / std::sqrt(kN));
  EXPECT_NEAR(sum_sq / kN, 1.0, 5 * std::sqrt(2.0 / kN));  // Var[z^2] = 2
  const double p2 = std::erfc(2.0 / std::sqrt(2.0));       // P(|z| > 2) = 0.0455
  EXPECT_NEAR(static_cast<double>(beyond_2) / kN, p2, 5 * std::sqrt(p2 * (1 - p2) / kN));
}

// Reference quantiles from SciPy 1.10 (scipy.stats.norm.ppf), an independent implementation.
constexpr std::pair<double, double> kScipyQuantiles[] = {
    {1e-300, -37.0470962993612},       {1e-100, -21.273453560965322},
    {1e-20, -9.262340089798409},       {1e-10, -6.361340902404056},
    {1e-05, -4.264890793922825},       {0.001, -3.090232306167813},
    {0.02425, -1.972961051311885},     {0.1, -1.2815515655446004},
    {0.3, -0.5244005127080409},        {0.5, 0.0},
    {0.7, 0.5244005127080407},         {0.975, 1.959963984540054},
    {0.99, 2.3263478740408408},        {1 - 1e-10, 6.361340889697422},
    {1 - 0x1.0p-53, 8.209536151601387}};

TEST(InverseNormalCdf, MatchesScipyQuantiles) {
  for (const auto& [p, x] : kScipyQuantiles) {
    EXPECT_NEAR(inverse_normal_cdf(p), x, 1e-13 * std::max(1.0, std::abs(x))) << "p = " << p;
  }
  EXPECT_EQ(inverse_normal_cdf(0.0), -INFINITY);
  EXPECT_EQ(inverse_normal_cdf(1.0), INFINITY);
}

TEST(InverseNormalCdf, FastVariantIsWithinAcklamsBound) {
  for (const auto& [p, x] : kScipyQuantiles) {
    EXPECT_NEAR(inverse_normal_cdf_fast(p), x, 1.2e-9 * std::abs(x)) << "p = " << p;
  }
  for (int k = 1; k < 2048; ++k) {
    const double p = k / 2048.0;
    const double x = inverse_normal_cdf(p);
    EXPECT_NEAR(inverse_normal_cdf_fast(p), x, 1.2e-9 * std::abs(x)) << "p = " << p;
  }
}

TEST(InverseNormalCdf, InvertsTheCdfOnAGrid) {
  for (int k = 1; k < 2000; ++k) {
    const double p = k / 2000.0;
    const double x = inverse_normal_cdf(p);
    EXPECT_NEAR(0.5 * std::erfc(-x / std::sqrt(2.0)), p, 4e-16) << "p = " << p;
  }
}

// On dyadic p both p and 1 - p are exact, so antisymmetry must hold bit for bit.
TEST(InverseNormalCdf, IsExactlyAntisymmetric) {
  for (int k = 1; k < 2048; ++k) {
    const double p = k / 2048.0;
    EXPECT_EQ(inverse_normal_cdf(p), -inverse_normal_cdf(1.0 - p)) << "p = " << p;
  }
}

}  // namespace
}  // namespace hmc::pf
