#include "pf/core/resampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "pf/core/particle_set.h"

namespace hmc::pf {
namespace {

TEST(NormalizeLogWeights, IsTheSoftmaxAndSurvivesHugeOffsets) {
  const std::vector<double> log_w = {-1000.0, -1001.0, -1000.0 - std::log(4.0),
                                     -std::numeric_limits<double>::infinity()};
  std::vector<double> w(4);
  EXPECT_DOUBLE_EQ(normalize_log_weights(log_w, w), -1000.0);
  // Hand-computed: proportional to 1, e^-1, 1/4, 0.
  const double z = 1.0 + std::exp(-1.0) + 0.25;
  EXPECT_NEAR(w[0], 1.0 / z, 1e-15);
  EXPECT_NEAR(w[1], std::exp(-1.0) / z, 1e-15);
  EXPECT_NEAR(w[2], 0.25 / z, 1e-15);
  EXPECT_EQ(w[3], 0.0);
}

TEST(NormalizeLogWeights, FallsBackToUniformWhenNothingIsFinite) {
  const double ninf = -std::numeric_limits<double>::infinity();
  const std::vector<double> log_w = {ninf, std::nan(""), ninf};
  std::vector<double> w(3);
  EXPECT_EQ(normalize_log_weights(log_w, w), ninf);
  for (double v : w) EXPECT_DOUBLE_EQ(v, 1.0 / 3.0);
}

TEST(EffectiveSampleSize, HandComputedCases) {
  EXPECT_DOUBLE_EQ(effective_sample_size(std::vector<double>(8, 0.125)), 8.0);
  EXPECT_DOUBLE_EQ(effective_sample_size(std::vector<double>{1.0, 0.0, 0.0}), 1.0);
  // 1 / (0.5^2 + 0.25^2 + 0.25^2) = 1 / 0.375.
  EXPECT_DOUBLE_EQ(effective_sample_size(std::vector<double>{0.5, 0.25, 0.25}), 1.0 / 0.375);
}

std::vector<double> test_weights(int n) {
  std::vector<double> w(n);
  for (int i = 0; i < n; ++i) w[i] = 1.0 + (i % 7) * (i % 3) + (i == 5 ? 20.0 : 0.0);
  const double s = std::accumulate(w.begin(), w.end(), 0.0);
  for (double& v : w) v /= s;
  return w;
}

std::vector<int> counts_of(const std::vector<int>& ancestors, int n) {
  std::vector<int> c(n, 0);
  for (int a : ancestors) ++c[a];
  return c;
}

// Systematic resampling's defining property: particle j gets floor(M w_j) or ceil(M w_j) copies.
TEST(SystematicResample, CountsAreFloorOrCeilOfExpected) {
  const int n = 50, m = 200;
  const auto w = test_weights(n);
  std::vector<int> ancestors(m);
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    RandomStream rng(seed, 0, kPopulation, 0);
    systematic_resample(w, rng, ancestors);
    ASSERT_TRUE(std::is_sorted(ancestors.begin(), ancestors.end()));
    const auto c = counts_of(ancestors, n);
    for (int j = 0; j < n; ++j) {
      const double expected = m * w[j];
      ASSERT_GE(c[j], std::floor(expected - 1e-9)) << "seed " << seed << " particle " << j;
      ASSERT_LE(c[j], std::ceil(expected + 1e-9)) << "seed " << seed << " particle " << j;
    }
  }
}

// Unbiasedness: over R repetitions the mean count of particle j is M w_j; each repetition's
// count is Binomial(M, w_j) for multinomial resampling, so the mean has standard error
// sqrt(M w_j (1 - w_j) / R). Also a chi-square check of the pooled counts.
void expect_unbiased(void (*resample)(std::span<const double>, RandomStream&, std::span<int>)) {
  const int n = 20, m = 100, reps = 4000;
  const auto w = test_weights(n);
  std::vector<double> total(n, 0.0);
  std::vector<int> ancestors(m);
  for (int r = 0; r < reps; ++r) {
    RandomStream rng(77, static_cast<std::uint64_t>(r), kPopulation, 0);
    resample(w, rng, ancestors);
    ASSERT_TRUE(std::is_sorted(ancestors.begin(), ancestors.end()));
    for (int a : ancestors) {
      ASSERT_GE(a, 0);
      ASSERT_LT(a, n);
      total[a] += 1.0;
    }
  }
  double chi2 = 0.0;
  for (int j = 0; j < n; ++j) {
    const double expected = static_cast<double>(m) * w[j];
    const double se = std::sqrt(m * w[j] * (1 - w[j]) / reps);
    EXPECT_NEAR(total[j] / reps, expected, 5 * se) << "particle " << j;
    chi2 += std::pow(total[j] - reps * expected, 2) / (reps * expected);
  }
  // 19 degrees of freedom: the 0.9999 quantile is 49.0.
  EXPECT_LT(chi2, 49.0);
}

TEST(MultinomialResample, CountsAreUnbiased) { expect_unbiased(&multinomial_resample); }
TEST(SystematicResample, CountsAreUnbiased) { expect_unbiased(&systematic_resample); }

TEST(MultinomialCounts, SumToTotalAndAreUnbiased) {
  const int n = 20, total = 100, reps = 4000;
  const auto w = test_weights(n);
  std::vector<int> counts(n);
  std::vector<double> sum(n, 0.0);
  for (int r = 0; r < reps; ++r) {
    RandomStream rng(3, static_cast<std::uint64_t>(r), kPopulation, 0);
    multinomial_counts(w, total, rng, counts);
    ASSERT_EQ(std::accumulate(counts.begin(), counts.end(), 0), total);
    for (int j = 0; j < n; ++j) sum[j] += counts[j];
  }
  for (int j = 0; j < n; ++j) {
    EXPECT_NEAR(sum[j] / reps, total * w[j], 5 * std::sqrt(total * w[j] * (1 - w[j]) / reps));
  }
}

TEST(MultinomialCounts, NeverPicksAZeroWeight) {
  const std::vector<double> w = {0.0, 0.5, 0.0, 0.5, 0.0};
  std::vector<int> counts(5);
  RandomStream rng(1, 0, 0, 0);
  multinomial_counts(w, 1000, rng, counts);
  EXPECT_EQ(counts[0] + counts[2] + counts[4], 0);
}

TEST(FindInCumulative, ReturnsTheFirstGreaterEntry) {
  const std::vector<double> c = {0.1, 0.3, 0.3, 0.9, 1.0};
  EXPECT_EQ(find_in_cumulative(c, 0.0), 0);
  EXPECT_EQ(find_in_cumulative(c, 0.1), 1);
  EXPECT_EQ(find_in_cumulative(c, 0.3), 3);  // skips the zero-weight entry 2
  EXPECT_EQ(find_in_cumulative(c, 0.95), 4);
  EXPECT_EQ(find_in_cumulative(c, 1.0), 4);  // clamps
}

TEST(ParticleSet, GatherCopiesStatesAndLikelihoodsAndResetsWeights) {
  ParticleSet set(3, 4);
  for (int i = 0; i < 4; ++i) {
    for (int d = 0; d < 3; ++d) set.x(d, i) = 10 * i + d;
    set.log_likelihoods()[i] = -i;
    set.partial_log_likelihoods()[i] = -2 * i;
    set.weights()[i] = 0.1 * (i + 1);
  }
  const std::vector<int> ancestors = {3, 3, 0};
  set.gather(ancestors);
  ASSERT_EQ(set.size(), 3);
  for (int i = 0; i < 3; ++i) {
    for (int d = 0; d < 3; ++d) EXPECT_EQ(set.x(d, i), 10 * ancestors[i] + d);
    EXPECT_EQ(set.log_likelihoods()[i], -ancestors[i]);
    EXPECT_EQ(set.partial_log_likelihoods()[i], -2 * ancestors[i]);
    EXPECT_DOUBLE_EQ(set.weights()[i], 1.0 / 3.0);
  }
  EXPECT_THROW(set.resize(5), std::invalid_argument);
  EXPECT_THROW(ParticleSet(0, 4), std::invalid_argument);
  EXPECT_THROW(ParticleSet(kMaxDim + 1, 4), std::invalid_argument);
}

}  // namespace
}  // namespace hmc::pf
