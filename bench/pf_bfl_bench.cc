// Our SIR against Orocos BFL's BootstrapFilter (the established C++ library), same 14-DOF
// Gaussian random-walk model (sigma 0.1 per component), same likelihood function, same N, one
// thread, multinomial resampling every step in both. At the end prints the CPU-time ratio per
// step (CPU time, not wall time, since both run on the calling thread of a shared machine).
#include <benchmark/benchmark.h>
#include <filter/bootstrapfilter.h>
#include <model/linearanalyticsystemmodel_gaussianuncertainty.h>
#include <model/measurementmodel.h>
#include <pdf/conditionalpdf.h>
#include <pdf/gaussian.h>
#include <pdf/linearanalyticconditionalgaussian.h>
#include <pdf/mcpdf.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "pf/filters/filter.h"

namespace hmc::pf {
namespace {

constexpr int kDim = 14;
constexpr double kSigma = 0.1;

class CheapLikelihood final : public StateLikelihood {
 public:
  double log_likelihood(std::span<const double> x, model::PartMask) const override {
    double s = 0.0;
    for (std::size_t d = 0; d < x.size(); ++d) s += (x[d] - 0.1) * (x[d] - 0.1);
    return -20.0 * s;
  }
};

using BflVector = MatrixWrapper::ColumnVector;

// BFL's measurement density p(z | x) calling the same likelihood (BFL wants p, not log p).
class BflLikelihood final : public BFL::ConditionalPdf<BflVector, BflVector> {
 public:
  explicit BflLikelihood(const StateLikelihood& likelihood)
      : BFL::ConditionalPdf<BflVector, BflVector>(1, 1), likelihood_(likelihood) {}
  BFL::Probability ProbabilityGet(const BflVector&) const override {
    const BflVector& x = ConditionalArgumentGet(0);
    double s[kDim];
    for (int d = 0; d < kDim; ++d) s[d] = x(d + 1);  // BFL vectors are 1-based
    return std::exp(
        likelihood_.log_likelihood(std::span<const double>(s, kDim), model::PartMask::kFullBody));
  }

 private:
  const StateLikelihood& likelihood_;
};

void BM_HmcSir(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  tbb::task_arena arena(1);
  FilterConfig config;
  config.filter = FilterKind::kSir;
  config.particles = n;
  config.resampling = Resampling::kMultinomial;
  const auto filter = make_filter(config, StateSpace::toy(kDim, kSigma, 6));
  ParticleSet set(kDim, n);
  Proposal prior;
  prior.spread.fill(0.2);
  const CheapLikelihood likelihood;
  arena.execute([&] { filter->initialize(set, prior); });
  StepContext context;
  for (auto _ : state) {
    ++context.frame;
    arena.execute([&] { benchmark::DoNotOptimize(filter->step(set, likelihood, context)); });
  }
}

void BM_BflBootstrap(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  MatrixWrapper::Matrix identity(kDim, kDim);
  identity = 0.0;
  MatrixWrapper::SymmetricMatrix covariance(kDim);
  covariance = 0.0;
  for (int d = 1; d <= kDim; ++d) {
    identity(d, d) = 1.0;
    covariance(d, d) = kSigma * kSigma;
  }
  BflVector zero(kDim);
  zero = 0.0;
  BFL::Gaussian noise(zero, covariance);
  BFL::LinearAnalyticConditionalGaussian system_pdf(identity, noise);
  BFL::LinearAnalyticSystemModelGaussianUncertainty system(&system_pdf);
  const CheapLikelihood likelihood;
  BflLikelihood measurement_pdf(likelihood);
  BFL::MeasurementModel<BflVector, BflVector> measurement(&measurement_pdf);

  MatrixWrapper::SymmetricMatrix prior_cov(kDim);
  prior_cov = 0.0;
  for (int d = 1; d <= kDim; ++d) prior_cov(d, d) = 0.04;
  BFL::Gaussian prior_gaussian(zero, prior_cov);
  std::vector<BFL::Sample<BflVector>> samples(n);
  prior_gaussian.SampleFrom(samples, n, CHOLESKY, nullptr);
  BFL::MCPdf<BflVector> prior(n, kDim);
  prior.ListOfSamplesSet(samples);
  BFL::BootstrapFilter<BflVector, BflVector> filter(&prior, 1, 0.0, MULTINOMIAL_RS);
  BflVector z(1);
  z = 0.0;
  for (auto _ : state) filter.Update(&system, &measurement, z);
}

BENCHMARK(BM_HmcSir)->Arg(100)->Arg(400)->Arg(1000)->Arg(4000);
BENCHMARK(BM_BflBootstrap)->Arg(100)->Arg(400)->Arg(1000)->Arg(4000);

// Prints the rows as usual and, at the end, BFL's time over ours per N.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      const std::string name = run.benchmark_name();
      const auto slash = name.find('/');
      const int n = std::stoi(name.substr(slash + 1));
      (name.rfind("BM_HmcSir", 0) == 0 ? hmc_ : bfl_)[n] = run.GetAdjustedCPUTime();
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%8s %14s %14s %10s\n", "N", "hmc sir ns", "BFL ns", "BFL / hmc");
    for (const auto& [n, ours] : hmc_) {
      const auto it = bfl_.find(n);
      if (it == bfl_.end()) continue;
      std::printf("%8d %14.1f %14.1f %10.2f\n", n, ours, it->second, it->second / ours);
    }
  }

 private:
  std::map<int, double> hmc_, bfl_;
};

}  // namespace
}  // namespace hmc::pf

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  hmc::pf::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
