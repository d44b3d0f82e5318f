// Counts heap allocations inside Filter::step: after construction and initialize(), a step
// (re-initialisation, sampling, likelihood batches, estimate) must allocate nothing. Global
// operator new is replaced in this binary only.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "pf/filters/filter.h"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace hmc::pf {
namespace {

class Quadratic final : public StateLikelihood {
 public:
  double log_likelihood(std::span<const double> x, model::PartMask mask) const override {
    const std::size_t end = mask == model::PartMask::kTorsoHead ? 6 : x.size();
    double s = 0.0;
    for (std::size_t d = 0; d < end; ++d) s += x[d] * x[d];
    return -50.0 * s;
  }
};

TEST(FilterAllocations, StepAllocatesNothing) {
  const StateSpace space = StateSpace::toy(14, 0.1, 6);
  const Quadratic likelihood;
  Proposal candidates[2];
  candidates[1].mean.fill(0.5);
  for (auto& c : candidates) c.spread.fill(0.1);
  for (const auto& entry : kFilterNames) {
    for (int threads : {1, 2}) {
      tbb::task_arena arena(threads);
      arena.execute([&] {
        FilterConfig config;
        config.filter = entry.value;
        config.budget = 800;
        const auto filter = make_filter(config, space);
        ParticleSet set(14, filter->particles());
        Proposal prior;
        prior.spread.fill(0.2);
        filter->initialize(set, prior);
        StepContext context;
        context.status = TrackStatus::kSearching;  // so the proposals are drawn
        context.proposals = candidates;
        context.frame = 1;
        filter->step(set, likelihood, context);  // warm-up: TBB's first use
        const long before = g_allocations.load();
        int reinitialised = 0;
        for (std::uint64_t t = 2; t < 8; ++t) {
          context.frame = t;
          reinitialised += filter->step(set, likelihood, context).reinitialised;
        }
        EXPECT_EQ(g_allocations.load() - before, 0) << entry.name << ", " << threads << " threads";
        EXPECT_GT(reinitialised, 0) << "the proposal path was not exercised";
      });
    }
  }
}

}  // namespace
}  // namespace hmc::pf
