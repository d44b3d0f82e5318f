// hmc's SIR filter step against Orocos BFL's BootstrapFilter (the established C++ library) set
// up the same way (bench/bfl_sir.h): 14 components, a diagonal random walk with the body's
// per-component sigmas (FilterConfig::sigma), the same likelihood function, the same N, one
// thread, multinomial resampling before every sampling step, and each step ending with the
// weighted mean (hmc's estimate taken as the plain posterior mean: no mode restriction, no
// tempering). tests/pf/bfl_kalman_test.cc checks that both estimate the same posterior.
//
// Also timed, labelled "BFL dense": BFL's generic linear-Gaussian system model
// (LinearAnalyticSystemModelGaussianUncertainty: a 14x14 product and a Cholesky per particle),
// which is what a BFL user gets without writing a ConditionalPdf.
//
// At the end prints per N the CPU time per step (CPU, not wall, since all run on the calling
// thread of a possibly shared machine; the median over repetitions when repeated) and BFL's
// time over hmc's. The rows are registered interleaved per N; tools/bench-bfl.sh repeats them
// in random order.
#include <benchmark/benchmark.h>
#include <model/linearanalyticsystemmodel_gaussianuncertainty.h>
#include <pdf/gaussian.h>
#include <pdf/linearanalyticconditionalgaussian.h>
#include <tbb/task_arena.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "bfl_sir.h"
#include "pf/filters/filter.h"

namespace hmc::pf {
namespace {

constexpr int kDim = 14;
constexpr double kPriorSpread = 0.2;
constexpr int kSizes[] = {100, 200, 400, 1000, 2000, 4000};

class CheapLikelihood final : public StateLikelihood {
 public:
  double log_likelihood(std::span<const double> x, model::PartMask) const override {
    double s = 0.0;
    for (std::size_t d = 0; d < x.size(); ++d) s += (x[d] - 0.1) * (x[d] - 0.1);
    return -20.0 * s;
  }
};

std::vector<double> body_sigmas() { return FilterConfig{}.sigma; }

void BM_HmcSir(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  tbb::task_arena arena(1);
  FilterConfig config;
  config.filter = FilterKind::kSir;
  config.particles = n;
  config.resampling = Resampling::kMultinomial;
  config.estimate_mode_radius = 0.0;
  config.estimate_weight_power = 1.0;
  StateSpace space = StateSpace::toy(kDim, 0.0, 6);
  const auto sigma = body_sigmas();
  for (int d = 0; d < kDim; ++d) space.sigma[d] = sigma[d];
  const auto filter = make_filter(config, space);
  ParticleSet set(kDim, n);
  Proposal prior;
  prior.spread.fill(kPriorSpread);
  const CheapLikelihood likelihood;
  arena.execute([&] { filter->initialize(set, prior); });
  StepContext context;
  for (auto _ : state) {
    ++context.frame;
    arena.execute([&] { benchmark::DoNotOptimize(filter->step(set, likelihood, context)); });
  }
}

void BM_BflSir(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto sigma = body_sigmas();
  const std::vector<double> mean(kDim, 0.0), spread(kDim, kPriorSpread);
  const CheapLikelihood likelihood;
  bfl::BootstrapSir filter(sigma, n, mean, spread, likelihood);
  for (auto _ : state) {
    filter.update();
    benchmark::DoNotOptimize(filter.mean());
  }
}

void BM_BflDense(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const auto sigma = body_sigmas();
  MatrixWrapper::Matrix identity(kDim, kDim);
  identity = 0.0;
  MatrixWrapper::SymmetricMatrix covariance(kDim);
  covariance = 0.0;
  for (int d = 1; d <= kDim; ++d) {
    identity(d, d) = 1.0;
    covariance(d, d) = sigma[d - 1] * sigma[d - 1];
  }
  bfl::Vector zero(kDim);
  zero = 0.0;
  BFL::Gaussian noise(zero, covariance);
  BFL::LinearAnalyticConditionalGaussian system_pdf(identity, noise);
  BFL::LinearAnalyticSystemModelGaussianUncertainty system(&system_pdf);
  const CheapLikelihood likelihood;
  bfl::LikelihoodPdf measurement_pdf(likelihood, kDim);
  BFL::MeasurementModel<bfl::Vector, bfl::Vector> measurement(&measurement_pdf);

  MatrixWrapper::SymmetricMatrix prior_cov(kDim);
  prior_cov = 0.0;
  for (int d = 1; d <= kDim; ++d) prior_cov(d, d) = kPriorSpread * kPriorSpread;
  BFL::Gaussian prior_gaussian(zero, prior_cov);
  std::vector<BFL::Sample<bfl::Vector>> samples(n);
  prior_gaussian.SampleFrom(samples, n, CHOLESKY, nullptr);
  BFL::MCPdf<bfl::Vector> prior(n, kDim);
  prior.ListOfSamplesSet(samples);
  BFL::BootstrapFilter<bfl::Vector, bfl::Vector> filter(&prior, 1, 0.0, MULTINOMIAL_RS);
  bfl::Vector z(1);
  z = 0.0;
  for (auto _ : state) {
    filter.Update(&system, &measurement, z);
    benchmark::DoNotOptimize(filter.PostGet()->ExpectedValueGet());
  }
}

// Prints the rows as usual and, at the end, the table per N.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      if (run.run_type == Run::RT_Aggregate && !median) continue;
      const std::string name = run.run_name.function_name;
      const int k = name == "BM_HmcSir" ? kHmc : name == "BM_BflSir" ? kBfl : kDense;
      Row& row = rows_[std::stoi(run.run_name.args)];
      // A median replaces the single runs; without repetitions the single run stands.
      if (median || !row.median[k])
        row.us[k] =
            run.GetAdjustedCPUTime() * 1e6 / benchmark::GetTimeUnitMultiplier(run.time_unit);
      row.median[k] = row.median[k] || median;
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf(
        "\nCPU time per filter step, one thread (BFL dense: its generic linear-Gaussian "
        "model)\n");
    std::printf("%6s %12s %12s %10s %14s %10s\n", "N", "hmc sir us", "BFL fair us", "fair/hmc",
                "BFL dense us", "dense/hmc");
    for (const auto& [n, r] : rows_) {
      const double* t = r.us;
      if (t[kHmc] <= 0.0 || t[kBfl] <= 0.0 || t[kDense] <= 0.0) continue;  // filtered out
      std::printf("%6d %12.1f %12.1f %10.2f %14.1f %10.2f\n", n, t[kHmc], t[kBfl],
                  t[kBfl] / t[kHmc], t[kDense], t[kDense] / t[kHmc]);
    }
  }

 private:
  enum { kHmc, kBfl, kDense };
  struct Row {
    double us[3] = {0.0, 0.0, 0.0};
    bool median[3] = {false, false, false};
  };
  std::map<int, Row> rows_;
};

}  // namespace
}  // namespace hmc::pf

int main(int argc, char** argv) {
  using namespace hmc::pf;
  for (const int n : kSizes) {
    benchmark::RegisterBenchmark("BM_HmcSir", BM_HmcSir)->Arg(n)->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark("BM_BflSir", BM_BflSir)->Arg(n)->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark("BM_BflDense", BM_BflDense)->Arg(n)->Unit(benchmark::kMicrosecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
