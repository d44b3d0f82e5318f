#include "pf/qmc/sobol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace hmc::pf {
namespace {

// Rows of a reference CSV written by tools/gen_sobol_reference.py (SciPy's unscrambled Sobol).
std::vector<std::vector<double>> read_reference(const std::string& name) {
  const std::string path = std::string(HMC_SOURCE_DIR) + "/tests/pf/data/" + name;
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error("cannot open " + path +
                             "; regenerate it with tools/gen_sobol_reference.py");
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(std::move(row));
  }
  return rows;
}

void expect_matches_reference(const std::string& name, int dim, int count) {
  const auto rows = read_reference(name);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(count));
  const Sobol sobol(dim);
  std::vector<double> p(dim);
  for (int i = 0; i < count; ++i) {
    ASSERT_EQ(rows[i].size(), static_cast<std::size_t>(dim));
    sobol.point(static_cast<std::uint32_t>(i), p);
    for (int d = 0; d < dim; ++d) {
      // Exact: every value is a dyadic rational with 10 bits.
      ASSERT_EQ(p[d], rows[i][d]) << "point " << i << " dimension " << d;
    }
  }
}

TEST(Sobol, UnscrambledEqualsScipyIn14Dimensions) {
  expect_matches_reference("sobol_d14_n1024.csv", 14, 1024);
}

TEST(Sobol, UnscrambledEqualsScipyInAll32TableDimensions) {
  expect_matches_reference("sobol_d32_n256.csv", 32, 256);
}

TEST(Sobol, RejectsUnsupportedDimensions) {
  EXPECT_THROW(Sobol(0), std::invalid_argument);
  EXPECT_THROW(Sobol(kSobolMaxDim + 1), std::invalid_argument);
}

// L2-star discrepancy by Warnock's formula (the square root, as scipy.stats.qmc.discrepancy).
double l2_star_discrepancy(const std::vector<std::vector<double>>& x) {
  const int n = static_cast<int>(x.size());
  const int d = static_cast<int>(x[0].size());
  double single = 0.0;
  for (const auto& p : x) {
    double prod = 1.0;
    for (double v : p) prod *= 1.0 - v * v;
    single += prod;
  }
  double pairs = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      double prod = 1.0;
      for (int k = 0; k < d; ++k) prod *= 1.0 - std::max(x[i][k], x[j][k]);
      pairs += prod;
    }
  }
  return std::sqrt(std::pow(3.0, -d) - std::pow(2.0, 1 - d) / n * single + pairs / n / n);
}

std::vector<std::vector<double>> unscrambled(int dim, int count) {
  const Sobol sobol(dim);
  std::vector<std::vector<double>> x(count, std::vector<double>(dim));
  for (int i = 0; i < count; ++i) sobol.point(static_cast<std::uint32_t>(i), x[i]);
  return x;
}

std::vector<std::vector<double>> scrambled(int dim, int count, std::uint64_t seed) {
  const Sobol sobol(dim);
  const SobolScramble scramble(dim, RandomStream(seed, 0, kPopulation, 0));
  std::vector<std::vector<double>> x(count, std::vector<double>(dim));
  for (int i = 0; i < count; ++i) {
    for (int d = 0; d < dim; ++d)
      x[i][d] = scramble.uniform(sobol, static_cast<std::uint32_t>(i), d);
  }
  return x;
}

// Checks the discrepancy code itself against SciPy's qmc.discrepancy(method="L2-star").
TEST(Discrepancy, WarnockFormulaMatchesScipy) {
  EXPECT_NEAR(l2_star_discrepancy(unscrambled(5, 1024)), 0.0015213073584988493, 1e-12);
  EXPECT_NEAR(l2_star_discrepancy(unscrambled(2, 16)), 0.047766230959700805, 1e-12);
}

TEST(SobolScramble, PointsStayInTheUnitCubeAndDifferFromTheUnscrambledSet) {
  const auto plain = unscrambled(15, 1024);
  const auto x = scrambled(15, 1024, 3);
  int moved = 0;
  for (int i = 0; i < 1024; ++i) {
    for (int d = 0; d < 15; ++d) {
      ASSERT_GE(x[i][d], 0.0);
      ASSERT_LT(x[i][d], 1.0);
      moved += x[i][d] != plain[i][d];
    }
  }
  EXPECT_GT(moved, 15 * 1024 * 9 / 10);
  EXPECT_NE(scrambled(15, 4, 3)[1], scrambled(15, 4, 4)[1]) << "the seed must matter";
}

// Owen scrambling keeps the net structure: the first 2^m points of every one-dimensional
// projection put exactly one point in each interval [k 2^-m, (k+1) 2^-m), and dimensions 0 and 1
// (t = 0) put exactly one point in every elementary box of area 2^-m.
TEST(SobolScramble, KeepsTheNetProperty) {
  constexpr int kM = 10;
  constexpr int kN = 1 << kM;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto x = scrambled(kSobolMaxDim, kN, seed);
    for (int d = 0; d < kSobolMaxDim; ++d) {
      std::vector<int> hits(kN, 0);
      for (const auto& p : x) ++hits[static_cast<int>(p[d] * kN)];
      for (int k = 0; k < kN; ++k) ASSERT_EQ(hits[k], 1) << "dimension " << d << " cell " << k;
    }
    for (int a = 0; a <= kM; ++a) {
      const int cols = 1 << a, rows = 1 << (kM - a);
      std::vector<int> hits(kN, 0);
      for (const auto& p : x) {
        ++hits[static_cast<int>(p[0] * cols) * rows + static_cast<int>(p[1] * rows)];
      }
      for (int k = 0; k < kN; ++k)
        ASSERT_EQ(hits[k], 1) << "box shape 2^-" << a << " x 2^-" << kM - a;
    }
  }
}

// Each scrambled point is uniform on the cube: over many seeds, point 0 (which is the origin
// before scrambling) has mean 1/2 and variance 1/12 in every dimension.
TEST(SobolScramble, EachPointIsUniformOverSeeds) {
  const Sobol sobol(4);
  constexpr int kSeeds = 20000;
  for (int d = 0; d < 4; ++d) {
    double sum = 0.0, sum_sq = 0.0;
    for (int s = 0; s < kSeeds; ++s) {
      const SobolScramble scramble(4, RandomStream(s, 0, kPopulation, 0));
      const double u = scramble.uniform(sobol, 0, d);
      sum += u;
      sum_sq += u * u;
    }
    EXPECT_NEAR(sum / kSeeds, 0.5, 5 * std::sqrt(1.0 / 12.0 / kSeeds)) << "dimension " << d;
    EXPECT_NEAR(sum_sq / kSeeds - 0.25, 1.0 / 12.0, 0.01) << "dimension " << d;
  }
}

// Low discrepancy survives the scrambling: far below the expected L2-star discrepancy of N
// independent uniform points, sqrt((2^-d - 3^-d) / N) (a closed form).
TEST(SobolScramble, DiscrepancyIsFarBelowPseudoRandom) {
  constexpr int kDim = 5, kN = 1024;
  const double random_expectation = std::sqrt((std::pow(2.0, -kDim) - std::pow(3.0, -kDim)) / kN);
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    EXPECT_LT(l2_star_discrepancy(scrambled(kDim, kN, seed)), 0.6 * random_expectation)
        << "seed " << seed;
  }
  // The same check on pseudo-random points fails, so the bound has teeth.
  RandomStream rng(1, 0, 0, 0);
  std::vector<std::vector<double>> r(kN, std::vector<double>(kDim));
  for (auto& p : r) {
    for (double& v : p) v = rng.uniform();
  }
  EXPECT_GT(l2_star_discrepancy(r), 0.6 * random_expectation);
}

TEST(SobolScramble, NormalsAreFiniteAndStandard) {
  const Sobol sobol(3);
  const SobolScramble scramble(3, RandomStream(9, 0, kPopulation, 0));
  constexpr int kN = 4096;
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double z = scramble.normal(sobol, static_cast<std::uint32_t>(i), 2);
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum_sq += z * z;
  }
  // A scrambled net integrates smooth functions much better than Monte Carlo; the Monte Carlo
  // 5-sigma bounds are loose upper limits.
  EXPECT_NEAR(sum / kN, 0.0, 5 / std::sqrt(kN));
  EXPECT_NEAR(sum_sq / kN, 1.0, 5 * std::sqrt(2.0 / kN));
}

}  // namespace
}  // namespace hmc::pf
