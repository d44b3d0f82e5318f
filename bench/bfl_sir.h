// Orocos BFL's BootstrapFilter set up as hmc's SIR filter is: a diagonal Gaussian random walk
// (per-component sigma, one normal draw per component through BFL's own generator, no matrix
// product or Cholesky), the same StateLikelihood, multinomial resampling before every sampling
// step. Shared by the BFL benchmark and the Kalman agreement test (tests/pf/bfl_kalman_test.cc).
//
// Resampling: BFL implements only MULTINOMIAL_RS (Ripley's sorted uniforms); its SYSTEMATIC_RS,
// STRATIFIED_RS and RESIDUAL_RS are empty cases that leave the set unresampled, so hmc must run
// Resampling::kMultinomial (its default is systematic) to match. With a resample period of 1,
// BFL resamples at the start of every Update but the first, as hmc's SIR does in step().
//
// Randomness: BFL draws from one process-wide boost::mt19937 with a fixed default seed, so a
// process replays the same draws; it cannot be seeded or shared between threads.
// Thread-safety: none (BFL's generator and its filters' scratch are shared state).
#pragma once

#include <filter/bootstrapfilter.h>
#include <model/measurementmodel.h>
#include <model/systemmodel.h>
#include <pdf/conditionalpdf.h>
#include <pdf/mcpdf.h>
#include <wrappers/rng/rng.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <span>
#include <vector>

#include "pf/filters/likelihood.h"

namespace hmc::pf::bfl {

using Vector = MatrixWrapper::ColumnVector;

/// p(x_t | x_{t-1}) = prod_d N(x_t[d]; x_{t-1}[d], sigma[d]^2), sampled one component at a time.
class RandomWalkPdf final : public BFL::ConditionalPdf<Vector, Vector> {
 public:
  explicit RandomWalkPdf(std::span<const double> sigma)
      : BFL::ConditionalPdf<Vector, Vector>(static_cast<int>(sigma.size()), 1),
        sigma_(sigma.begin(), sigma.end()) {}

  using BFL::ConditionalPdf<Vector, Vector>::SampleFrom;
  bool SampleFrom(BFL::Sample<Vector>& one_sample, int /*method*/, void* /*args*/) const override {
    const Vector& x = ConditionalArgumentGet(0);
    Vector& out = one_sample.ValueGet();
    for (std::size_t d = 0; d < sigma_.size(); ++d) {
      const unsigned i = static_cast<unsigned>(d) + 1;  // BFL vectors are 1-based
      out(i) = x(i) + BFL::rnorm(0.0, sigma_[d]);
    }
    return true;
  }

  BFL::Probability ProbabilityGet(const Vector& x_new) const override {
    const Vector& x = ConditionalArgumentGet(0);
    double log_p = 0.0;
    for (std::size_t d = 0; d < sigma_.size(); ++d) {
      const unsigned i = static_cast<unsigned>(d) + 1;
      const double z = (x_new(i) - x(i)) / sigma_[d];
      log_p -= 0.5 * z * z + std::log(sigma_[d] * std::sqrt(2.0 * std::numbers::pi));
    }
    return std::exp(log_p);
  }

 private:
  std::vector<double> sigma_;
};

/// p(z | x) = exp(likelihood.log_likelihood(x, kFullBody)); BFL weights by p, not log p, and
/// ignores z (the likelihood holds its measurement).
class LikelihoodPdf final : public BFL::ConditionalPdf<Vector, Vector> {
 public:
  LikelihoodPdf(const StateLikelihood& likelihood, int dim)
      : BFL::ConditionalPdf<Vector, Vector>(1, 1), likelihood_(likelihood), dim_(dim) {}

  BFL::Probability ProbabilityGet(const Vector& /*z*/) const override {
    const Vector& x = ConditionalArgumentGet(0);
    double s[kMaxDim];
    for (int d = 0; d < dim_; ++d) s[d] = x(static_cast<unsigned>(d) + 1);
    return std::exp(
        likelihood_.log_likelihood(std::span<const double>(s, dim_), model::PartMask::kFullBody));
  }

 private:
  const StateLikelihood& likelihood_;
  int dim_;
};

/// BFL's bootstrap filter over `n` particles drawn from N(prior_mean, diag(prior_spread^2)).
class BootstrapSir {
 public:
  BootstrapSir(std::span<const double> sigma, int n, std::span<const double> prior_mean,
               std::span<const double> prior_spread, const StateLikelihood& likelihood)
      : dim_(static_cast<int>(sigma.size())),
        system_pdf_(sigma),
        system_(&system_pdf_),
        measurement_pdf_(likelihood, dim_),
        measurement_(&measurement_pdf_),
        prior_(static_cast<unsigned>(n), static_cast<unsigned>(dim_)),
        z_(1) {
    std::vector<BFL::Sample<Vector>> samples(static_cast<std::size_t>(n),
                                             BFL::Sample<Vector>(static_cast<unsigned>(dim_)));
    for (auto& s : samples) {
      for (int d = 0; d < dim_; ++d) {
        s.ValueGet()(static_cast<unsigned>(d) + 1) = BFL::rnorm(prior_mean[d], prior_spread[d]);
      }
    }
    prior_.ListOfSamplesSet(samples);
    filter_ =
        std::make_unique<BFL::BootstrapFilter<Vector, Vector>>(&prior_, 1, 0.0, MULTINOMIAL_RS);
    z_ = 0.0;
  }

  /// One frame: resample (not on the first), sample the random walk, weight by the likelihood.
  void update() { filter_->Update(&system_, &measurement_, z_); }
  /// The weighted mean of the current set.
  Vector mean() { return filter_->PostGet()->ExpectedValueGet(); }
  /// Effective sample size 1 / sum(w^2) of the current (normalised) weights, particles.
  double ess() {
    double s = 0.0;
    for (const auto& ws : filter_->PostGet()->ListOfSamplesGet()) {
      s += ws.WeightGet() * ws.WeightGet();
    }
    return 1.0 / s;
  }

 private:
  int dim_;
  RandomWalkPdf system_pdf_;
  BFL::SystemModel<Vector> system_;
  LikelihoodPdf measurement_pdf_;
  BFL::MeasurementModel<Vector, Vector> measurement_;
  BFL::MCPdf<Vector> prior_;
  std::unique_ptr<BFL::BootstrapFilter<Vector, Vector>> filter_;
  Vector z_;
};

}  // namespace hmc::pf::bfl
