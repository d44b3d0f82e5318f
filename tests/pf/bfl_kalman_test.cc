// hmc's SIR filter and Orocos BFL's bootstrap filter set up alike (bench/bfl_sir.h) estimate the
// same posterior: on a linear-Gaussian random walk with Gaussian measurements the Kalman filter
// gives that posterior exactly, and both particle means must stay within Monte Carlo error of
// its mean, and of each other. This is what makes pf_bfl_bench's timing a comparison of two
// implementations of one filter.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "bfl_sir.h"
#include "pf/filters/filter.h"

namespace hmc::pf {
namespace {

constexpr int kDim = 2;
constexpr int kParticles = 1000;
constexpr int kSteps = 25;
constexpr int kRuns = 8;
// The model: x_t = x_{t-1} + N(0, q^2) per component, z_t = x_t + N(0, r^2), x_0 ~ N(0, p0).
constexpr std::array<double, kDim> kWalkSigma{0.1, 0.2};
constexpr std::array<double, kDim> kMeasurementSigma{0.4, 0.5};
constexpr std::array<double, kDim> kPriorSpread{0.5, 0.5};

// log p(z | x) for the current measurement z.
class MeasurementLikelihood final : public StateLikelihood {
 public:
  void set(const std::array<double, kDim>& z) { z_ = z; }
  double log_likelihood(std::span<const double> x, model::PartMask) const override {
    double s = 0.0;
    for (int d = 0; d < kDim; ++d) {
      const double e = (x[d] - z_[d]) / kMeasurementSigma[d];
      s += e * e;
    }
    return -0.5 * s;
  }

 private:
  std::array<double, kDim> z_{};
};

struct Series {
  // [step][component]
  std::vector<std::array<double, kDim>> mean, sd, ess;
};

// A simulated walk's measurements, fixed by the seed.
std::vector<std::array<double, kDim>> measurements() {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> normal;
  std::array<double, kDim> x{};
  for (int d = 0; d < kDim; ++d) x[d] = kPriorSpread[d] * normal(rng);
  std::vector<std::array<double, kDim>> z(kSteps);
  for (auto& zt : z) {
    for (int d = 0; d < kDim; ++d) {
      x[d] += kWalkSigma[d] * normal(rng);
      zt[d] = x[d] + kMeasurementSigma[d] * normal(rng);
    }
  }
  return z;
}

Series kalman(const std::vector<std::array<double, kDim>>& z) {
  Series s;
  std::array<double, kDim> m{}, p{};
  for (int d = 0; d < kDim; ++d) p[d] = kPriorSpread[d] * kPriorSpread[d];
  for (const auto& zt : z) {
    std::array<double, kDim> sd{};
    for (int d = 0; d < kDim; ++d) {
      p[d] += kWalkSigma[d] * kWalkSigma[d];
      const double gain = p[d] / (p[d] + kMeasurementSigma[d] * kMeasurementSigma[d]);
      m[d] += gain * (zt[d] - m[d]);
      p[d] *= 1.0 - gain;
      sd[d] = std::sqrt(p[d]);
    }
    s.mean.push_back(m);
    s.sd.push_back(sd);
  }
  return s;
}

Series run_hmc(const std::vector<std::array<double, kDim>>& z, std::uint64_t seed,
               double sigma_scale) {
  FilterConfig config;
  config.filter = FilterKind::kSir;
  config.particles = kParticles;
  config.resampling = Resampling::kMultinomial;
  config.seed = seed;
  config.estimate_mode_radius = 0.0;  // the plain posterior mean
  config.estimate_weight_power = 1.0;
  StateSpace space = StateSpace::toy(kDim, 0.0, 1);
  for (int d = 0; d < kDim; ++d) space.sigma[d] = kWalkSigma[d] * sigma_scale;
  const auto filter = make_filter(config, space);
  ParticleSet set(kDim, kParticles);
  Proposal prior;
  for (int d = 0; d < kDim; ++d) prior.spread[d] = kPriorSpread[d];
  tbb::task_arena arena(1);
  MeasurementLikelihood likelihood;
  Series s;
  arena.execute([&] { filter->initialize(set, prior); });
  for (std::size_t t = 0; t < z.size(); ++t) {
    likelihood.set(z[t]);
    StepContext context;
    context.frame = t + 1;
    const Estimate e = arena.execute([&] { return filter->step(set, likelihood, context); });
    std::array<double, kDim> m{}, ess{};
    for (int d = 0; d < kDim; ++d) {
      m[d] = e.mean[d];
      ess[d] = e.ess;
    }
    s.mean.push_back(m);
    s.ess.push_back(ess);
  }
  return s;
}

// BFL draws from its process-wide generator, so consecutive runs are independent.
Series run_bfl(const std::vector<std::array<double, kDim>>& z) {
  std::vector<double> sigma(kDim), mean(kDim, 0.0), spread(kDim);
  for (int d = 0; d < kDim; ++d) {
    sigma[d] = kWalkSigma[d];
    spread[d] = kPriorSpread[d];
  }
  MeasurementLikelihood likelihood;
  bfl::BootstrapSir filter(sigma, kParticles, mean, spread, likelihood);
  Series s;
  for (const auto& zt : z) {
    likelihood.set(zt);
    filter.update();
    const bfl::Vector v = filter.mean();
    const double ess = filter.ess();
    std::array<double, kDim> m{}, e{};
    for (int d = 0; d < kDim; ++d) {
      m[d] = v(static_cast<unsigned>(d) + 1);
      e[d] = ess;
    }
    s.mean.push_back(m);
    s.ess.push_back(e);
  }
  return s;
}

// Errors of a particle mean in units of the Monte Carlo standard error of a weighted mean,
// posterior sd / sqrt(ESS), RMS over every run, step and component. A bootstrap filter's error
// exceeds that one-step figure by the resampling noise it carries from earlier steps: both
// implementations measure about 2.3 on this model, so kMaxRms = 3 leaves that margin; a walk
// sigma off by 20 % measures about 4 (the second test).
constexpr double kMaxRms = 3.0;

struct Comparison {
  double hmc = 0.0;      // hmc's mean against the Kalman mean
  double bfl = 0.0;      // BFL's mean against the Kalman mean
  double between = 0.0;  // hmc's against BFL's, in their combined standard error
};

Comparison compare(double hmc_sigma_scale) {
  const auto z = measurements();
  const Series exact = kalman(z);
  Comparison c;
  int count = 0;
  for (int r = 0; r < kRuns; ++r) {
    const Series hmc = run_hmc(z, 1 + r, hmc_sigma_scale);
    const Series bfl = run_bfl(z);
    for (int t = 0; t < kSteps; ++t) {
      for (int d = 0; d < kDim; ++d) {
        const double sd = exact.sd[t][d];
        const double h = (hmc.mean[t][d] - exact.mean[t][d]) / (sd / std::sqrt(hmc.ess[t][d]));
        const double b = (bfl.mean[t][d] - exact.mean[t][d]) / (sd / std::sqrt(bfl.ess[t][d]));
        const double between = (hmc.mean[t][d] - bfl.mean[t][d]) /
                               (sd * std::sqrt(1.0 / hmc.ess[t][d] + 1.0 / bfl.ess[t][d]));
        c.hmc += h * h;
        c.bfl += b * b;
        c.between += between * between;
        ++count;
      }
    }
  }
  c.hmc = std::sqrt(c.hmc / count);
  c.bfl = std::sqrt(c.bfl / count);
  c.between = std::sqrt(c.between / count);
  std::printf("RMS error in standard errors: hmc %.2f, BFL %.2f, hmc - BFL %.2f\n", c.hmc, c.bfl,
              c.between);
  return c;
}

TEST(BflKalman, BothFiltersMatchTheKalmanPosteriorMean) {
  const Comparison c = compare(1.0);
  EXPECT_LT(c.hmc, kMaxRms);
  EXPECT_LT(c.bfl, kMaxRms);
  EXPECT_LT(c.between, kMaxRms);
  // Neither carries much more Monte Carlo error than the other.
  EXPECT_LT(c.hmc / c.bfl, 1.5);
  EXPECT_GT(c.hmc / c.bfl, 0.67);
}

// The check has the power to see a filter diffusing with the wrong sigma.
TEST(BflKalman, AWalkSigmaOffByAFifthFailsTheCheck) {
  for (const double scale : {0.8, 1.25}) {
    const Comparison c = compare(scale);
    EXPECT_GT(c.hmc, kMaxRms) << "sigma x " << scale;
    EXPECT_GT(c.between, kMaxRms) << "sigma x " << scale;
  }
}

}  // namespace
}  // namespace hmc::pf
