// Particle-filter costs (Release): each filter's full step with a cheap likelihood at N
// likelihood evaluations per frame on 1 and 2 threads, the bare likelihood batch as a
// baseline (step minus baseline = filter overhead), and Sobol generation.
//
// Counters: per_eval is the step's wall time divided by its likelihood evaluations; compare
// a filter's row with BM_LikelihoodBatch at the same N and threads for its overhead per
// particle. The table at the end gives each row's 2-thread speed-up.
#include <benchmark/benchmark.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "pf/filters/filter.h"
#include "pf/qmc/sobol.h"

namespace hmc::pf {
namespace {

constexpr int kDim = 14;

// About as cheap as a likelihood can be: a quadratic around a fixed state.
class CheapLikelihood final : public StateLikelihood {
 public:
  double log_likelihood(std::span<const double> x, model::PartMask mask) const override {
    const std::size_t end = mask == model::PartMask::kTorsoHead ? 6 : x.size();
    double s = 0.0;
    for (std::size_t d = 0; d < end; ++d) s += (x[d] - 0.1) * (x[d] - 0.1);
    return -20.0 * s;
  }
};

void set_counters(benchmark::State& state, double evaluations) {
  // An inverted rate is seconds per evaluation, printed with an SI prefix (e.g. "785n").
  state.counters["per_eval"] = benchmark::Counter(
      evaluations, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_FilterStep(benchmark::State& state) {
  const auto kind = static_cast<FilterKind>(state.range(0));
  const int budget = static_cast<int>(state.range(1));
  tbb::task_arena arena(static_cast<int>(state.range(2)));
  FilterConfig config;
  config.filter = kind;
  config.budget = budget;
  const auto filter = make_filter(config, StateSpace::toy(kDim, 0.1, 6));
  ParticleSet set(kDim, filter->particles());
  Proposal prior;
  prior.spread.fill(0.2);
  const CheapLikelihood likelihood;
  arena.execute([&] { filter->initialize(set, prior); });
  StepContext context;
  for (auto _ : state) {
    ++context.frame;
    arena.execute([&] { benchmark::DoNotOptimize(filter->step(set, likelihood, context)); });
  }
  state.SetLabel(std::string(filter->name()));
  set_counters(state, static_cast<double>(filter->evaluations_per_step()));
}

void BM_LikelihoodBatch(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  tbb::task_arena arena(static_cast<int>(state.range(1)));
  ParticleSet set(kDim, n);
  std::vector<double> out(n);
  const CheapLikelihood likelihood;
  for (auto _ : state) {
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, n, 16), [&](const tbb::blocked_range<int>& r) {
        for (int i = r.begin(); i != r.end(); ++i) {
          double x[kDim];
          set.load(i, x);
          out[i] = likelihood.log_likelihood(std::span<const double>(x, kDim),
                                             model::PartMask::kFullBody);
        }
      });
    });
    benchmark::DoNotOptimize(out.data());
  }
  set_counters(state, n);
}

void filter_args(benchmark::internal::Benchmark* b) {
  for (int kind = 0; kind < static_cast<int>(kFilterNames.size()); ++kind) {
    for (int n : {100, 400, 1000, 4000}) {
      for (int threads : {1, 2}) b->Args({kind, n, threads});
    }
  }
  b->ArgNames({"filter", "evals", "threads"})->UseRealTime();
}
BENCHMARK(BM_FilterStep)->Apply(filter_args);
BENCHMARK(BM_LikelihoodBatch)
    ->ArgsProduct({{100, 400, 1000, 4000}, {1, 2}})
    ->ArgNames({"evals", "threads"})
    ->UseRealTime();

// 1024 scrambled 15-D points mapped to normals: what a qrs step draws at N = 1024.
void BM_SobolScrambledNormals(benchmark::State& state) {
  const int dim = static_cast<int>(state.range(0));
  const Sobol sobol(dim);
  std::uint64_t frame = 0;
  double sum = 0.0;
  for (auto _ : state) {
    const SobolScramble scramble(dim, RandomStream(1, ++frame, kPopulation, 0));
    for (std::uint32_t i = 0; i < 1024; ++i) {
      for (int d = 0; d < dim; ++d) sum += scramble.normal(sobol, i, d);
    }
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations() * 1024 * dim);
}
BENCHMARK(BM_SobolScrambledNormals)->Arg(15);

void BM_SobolPoints(benchmark::State& state) {
  const Sobol sobol(15);
  std::uint32_t bits = 0;
  for (auto _ : state) {
    for (std::uint32_t i = 0; i < 1024; ++i) {
      for (int d = 0; d < 15; ++d) bits ^= sobol.component_bits(i, d);
    }
  }
  benchmark::DoNotOptimize(bits);
  state.SetItemsProcessed(state.iterations() * 1024 * 15);
}
BENCHMARK(BM_SobolPoints);

void BM_PseudoRandomNormals(benchmark::State& state) {
  double sum = 0.0;
  std::uint32_t particle = 0;
  for (auto _ : state) {
    RandomStream rng(1, 0, ++particle, 0);
    for (int d = 0; d < 15; ++d) sum += rng.normal();
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations() * 15);
}
BENCHMARK(BM_PseudoRandomNormals);

// Prints the rows as usual and, at the end, the 2-thread speed-up of every step row.
class ScalingReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      std::string name = run.benchmark_name();
      const auto at = name.find("/threads:");
      if (at == std::string::npos) continue;
      const int threads = name[at + 9] - '0';
      name.erase(at, 10);
      if (!run.report_label.empty()) name += " " + run.report_label;
      (threads == 1 ? one_ : two_)[name] = run.GetAdjustedRealTime();
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%-60s %12s %12s %8s\n", "step (wall time)", "1 thread", "2 threads", "speed-up");
    for (const auto& [name, t1] : one_) {
      const auto it = two_.find(name);
      if (it == two_.end()) continue;
      std::printf("%-60s %12.0f %12.0f %8.2f\n", name.c_str(), t1, it->second, t1 / it->second);
    }
  }

 private:
  std::map<std::string, double> one_, two_;
};

}  // namespace
}  // namespace hmc::pf

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  hmc::pf::ScalingReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
