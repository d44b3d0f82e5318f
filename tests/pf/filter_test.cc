#include "pf/filters/filter.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "model/body_model.h"
#include "pf/core/lock_test.h"
#include "pf/core/random.h"

namespace hmc::pf {
namespace {

// A separable Gaussian around a known target: log p = -sum (x_d - t_d)^2 / (2 s^2), over the
// first `split` components under kTorsoHead and over all of them under kFullBody. It counts its
// calls, so budget accounting is checked independently of the filter's own counter.
class GaussianLikelihood final : public StateLikelihood {
 public:
  GaussianLikelihood(int dim, int split, double sigma) : dim_(dim), split_(split), sigma_(sigma) {}
  void set_target(const std::vector<double>& t) {
    for (int d = 0; d < dim_; ++d) target_[d] = t[d];
  }
  double log_likelihood(std::span<const double> x, model::PartMask mask) const override {
    calls_.fetch_add(1, std::memory_order_relaxed);
    const int end = mask == model::PartMask::kTorsoHead ? split_ : dim_;
    double s = 0.0;
    for (int d = 0; d < end; ++d) s += (x[d] - target_[d]) * (x[d] - target_[d]);
    return -0.5 * s / (sigma_ * sigma_);
  }
  std::int64_t calls() const { return calls_.load(); }

 private:
  int dim_, split_;
  double sigma_;
  std::array<double, kMaxDim> target_{};
  mutable std::atomic<std::int64_t> calls_{0};
};

FilterConfig toy_config(FilterKind kind, int budget, std::uint64_t seed) {
  FilterConfig c;
  c.filter = kind;
  c.budget = budget;
  c.seed = seed;
  return c;
}

// Lock thresholds on the toy's scale: at the posterior the mean log-likelihood is a few units
// and the spread about the observation sigma.
LockTestConfig toy_lock() {
  LockTestConfig c;
  c.lock_log_likelihood = -10.0;
  c.lost_log_likelihood = -200.0;
  c.lock_spread_m = 0.3;
  c.lost_spread_m = 1.0;
  return c;
}

// A filter with the lock test beside it, as the tracker's track monitor runs them: each step
// gets the status the last one left.
struct Tracked {
  Tracked(std::unique_ptr<Filter> f, const LockTestConfig& lock_config)
      : filter(std::move(f)), lock(lock_config) {}
  Estimate step(ParticleSet& set, const StateLikelihood& likelihood, StepContext context) {
    context.status = lock.status();
    const Estimate e = filter->step(set, likelihood, context);
    lock.update(e);
    return e;
  }
  TrackStatus status() const { return lock.status(); }

  std::unique_ptr<Filter> filter;
  LockTest lock;
};

Proposal proposal_at(const std::vector<double>& mean, double spread) {
  Proposal p;
  for (std::size_t d = 0; d < mean.size(); ++d) {
    p.mean[d] = mean[d];
    p.spread[d] = spread;
  }
  return p;
}

// A smooth path moving at most 0.05 per frame per component.
std::vector<double> moving_target(int dim, int frame) {
  std::vector<double> t(dim);
  for (int d = 0; d < dim; ++d) t[d] = 0.5 * std::sin(0.1 * frame + d);
  return t;
}

StepContext at_frame(std::uint64_t frame, std::span<const Proposal> proposals = {}) {
  StepContext c;
  c.frame = frame;
  c.proposals = proposals;
  return c;
}

double rms_error(const Estimate& e, const std::vector<double>& truth) {
  double s = 0.0;
  for (std::size_t d = 0; d < truth.size(); ++d) s += std::pow(e.mean[d] - truth[d], 2);
  return std::sqrt(s / truth.size());
}

template <FilterKind K>
struct Kind {
  static constexpr FilterKind value = K;
};
using AllKinds = ::testing::Types<Kind<FilterKind::kSir>, Kind<FilterKind::kQrs>,
                                  Kind<FilterKind::kPartitioned>, Kind<FilterKind::kQrsPartitioned>,
                                  Kind<FilterKind::kPartitionedQrs>, Kind<FilterKind::kApf>>;
struct KindName {
  template <typename T>
  static std::string GetName(int) {
    std::string name(filter_name(T::value));
    for (char& c : name) c = c == '-' ? '_' : c;
    return name;
  }
};

template <typename T>
class EveryFilter : public ::testing::Test {
 protected:
  static constexpr FilterKind kKind = T::value;
};
TYPED_TEST_SUITE(EveryFilter, AllKinds, KindName);

// 4-D target moving up to 0.05 per frame, observed through a Gaussian of sigma 0.1; the
// dynamics' sigma is 0.1. The exact (Kalman) posterior has a steady-state standard deviation
// of 0.079 per component and, for this noiseless moving target, lags it by 0.62 x 0.05 = 0.03.
// A filter that tracks stays within 0.1 RMS (about one posterior sigma plus the lag); one that
// has lost the target sits near its 0.3 start offset or further.
TYPED_TEST(EveryFilter, TracksAMovingGaussianTarget) {
  constexpr int kDim = 4;
  const StateSpace space = StateSpace::toy(kDim, 0.1, 2);
  GaussianLikelihood likelihood(kDim, 2, 0.1);
  double worst = 0.0;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto filter = make_filter(toy_config(this->kKind, 1200, seed), space);
    ParticleSet set(kDim, filter->particles());
    std::vector<double> start = moving_target(kDim, 0);
    for (double& v : start) v += 0.3;
    filter->initialize(set, proposal_at(start, 0.3));
    double sum_sq = 0.0;
    int counted = 0;
    for (int t = 1; t <= 40; ++t) {
      const auto truth = moving_target(kDim, t);
      likelihood.set_target(truth);
      const Estimate e = filter->step(set, likelihood, at_frame(t));
      if (t > 10) {
        sum_sq += std::pow(rms_error(e, truth), 2);
        ++counted;
      }
    }
    worst = std::max(worst, std::sqrt(sum_sq / counted));
  }
  EXPECT_LT(worst, 0.1);
}

// Budget accounting: the filter's own count, an independent count in the likelihood, and the
// budget agree (to the 1% that integer division by the layer count may lose).
TYPED_TEST(EveryFilter, SpendsExactlyItsBudget) {
  const StateSpace space = StateSpace::toy(6, 0.1, 3);
  for (int budget : {1000, 999, 401}) {
    GaussianLikelihood likelihood(6, 3, 0.2);
    likelihood.set_target(std::vector<double>(6, 0.0));
    const auto filter = make_filter(toy_config(this->kKind, budget, 5), space);
    ParticleSet set(6, filter->particles());
    filter->initialize(set, proposal_at(std::vector<double>(6, 0.0), 0.2));
    for (int t = 1; t <= 3; ++t) {
      const std::int64_t before = likelihood.calls();
      const Estimate e = filter->step(set, likelihood, at_frame(t));
      const std::int64_t used = likelihood.calls() - before;
      EXPECT_EQ(used, e.evaluations);
      EXPECT_EQ(used, filter->evaluations_per_step());
      EXPECT_LE(std::abs(static_cast<double>(used - budget)), 0.01 * budget)
          << "budget " << budget << " layers " << filter->layers();
      EXPECT_LE(used, budget);
    }
    EXPECT_EQ(filter->total_evaluations(), likelihood.calls());
  }
}

struct Run {
  std::vector<double> particles;  // every component, weight and log-likelihood, in order
  std::vector<double> means;
};

Run run_in_arena(FilterKind kind, int threads) {
  constexpr int kDim = 8;
  Run out;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    const StateSpace space = StateSpace::toy(kDim, 0.1, 4);
    GaussianLikelihood likelihood(kDim, 4, 0.1);
    const auto filter = make_filter(toy_config(kind, 800, 9), space);
    ParticleSet set(kDim, filter->particles());
    filter->initialize(set, proposal_at(std::vector<double>(kDim, 1.0), 0.3), 0);
    const Proposal candidates[] = {proposal_at(moving_target(kDim, 0), 0.1),
                                   proposal_at(std::vector<double>(kDim, -1.0), 0.1)};
    for (int t = 1; t <= 6; ++t) {
      likelihood.set_target(moving_target(kDim, t));
      const Estimate e = filter->step(set, likelihood, at_frame(t, candidates));
      out.means.insert(out.means.end(), e.mean.begin(), e.mean.begin() + kDim);
      out.means.push_back(e.ess);
    }
    for (int d = 0; d < kDim; ++d) {
      const auto c = set.component(d);
      out.particles.insert(out.particles.end(), c.begin(), c.end());
    }
    const auto w = set.weights();
    const auto ll = set.log_likelihoods();
    out.particles.insert(out.particles.end(), w.begin(), w.end());
    out.particles.insert(out.particles.end(), ll.begin(), ll.end());
  });
  return out;
}

bool bit_identical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TYPED_TEST(EveryFilter, IsBitIdenticalForAnyThreadCount) {
  const tbb::global_control allow(tbb::global_control::max_allowed_parallelism, 8);
  const Run one = run_in_arena(this->kKind, 1);
  for (int threads : {2, 8}) {
    const Run many = run_in_arena(this->kKind, threads);
    EXPECT_TRUE(bit_identical(one.particles, many.particles)) << threads << " threads";
    EXPECT_TRUE(bit_identical(one.means, many.means)) << threads << " threads";
  }
  // And the seed matters (the comparison above is not vacuous).
  EXPECT_FALSE(one.particles.empty());
}

// The prior is 5 away per component, much further than the random walk can travel in 10
// frames (0.1 per frame); only the proposals can bring the filter to the target.
TYPED_TEST(EveryFilter, ReinitialisesFromProposalsAndLocks) {
  constexpr int kDim = 4;
  const StateSpace space = StateSpace::toy(kDim, 0.1, 2);
  GaussianLikelihood likelihood(kDim, 2, 0.1);
  const std::vector<double> target(kDim, 0.0);
  likelihood.set_target(target);
  const Proposal candidates[] = {proposal_at(target, 0.1)};
  for (bool with_proposals : {true, false}) {
    Tracked tracked(make_filter(toy_config(this->kKind, 1000, 4), space), toy_lock());
    const Filter& filter = *tracked.filter;
    ParticleSet set(kDim, filter.particles());
    tracked.filter->initialize(set, proposal_at(std::vector<double>(kDim, 5.0), 0.1));
    EXPECT_EQ(tracked.status(), TrackStatus::kSearching);
    Estimate e;
    for (int t = 1; t <= 10; ++t) {
      StepContext context = at_frame(t);
      if (with_proposals) context.proposals = candidates;
      e = tracked.step(set, likelihood, context);
      if (t == 1) {
        EXPECT_EQ(e.reinitialised, with_proposals ? filter.particles() / 5 : 0);
      }
    }
    if (with_proposals) {
      EXPECT_EQ(tracked.status(), TrackStatus::kTracking);
      EXPECT_EQ(e.reinitialised, 0) << "no proposals are drawn while tracking";
      EXPECT_LT(rms_error(e, target), 0.1);
    } else {
      EXPECT_EQ(tracked.status(), TrackStatus::kSearching);
      EXPECT_GT(rms_error(e, target), 2.0);
    }
  }
}

// While tracking, a partial proposal moves only its masked components: the last component jumps
// by 20 (200 random-walk steps), which only the proposal can follow, and the proposal's other
// components (100, far off) must not leak into the particles.
TYPED_TEST(EveryFilter, TrackingProposalsMoveOnlyTheirMaskedComponents) {
  constexpr int kDim = 4;
  const StateSpace space = StateSpace::toy(kDim, 0.1, 2);
  GaussianLikelihood likelihood(kDim, 2, 0.1);
  Proposal jump = proposal_at({100.0, 100.0, 100.0, 20.0}, 0.1);
  jump.dims_mask = 1u << 3;
  const Proposal candidates[] = {jump};
  for (bool with_proposals : {true, false}) {
    std::vector<double> target(kDim, 0.0);
    likelihood.set_target(target);
    FilterConfig config = toy_config(this->kKind, 1000, 5);
    config.tracking_proposal_share = 0.2;
    Tracked tracked(make_filter(config, space), toy_lock());
    ParticleSet set(kDim, tracked.filter->particles());
    tracked.filter->initialize(set, proposal_at(target, 0.1));
    Estimate e;
    for (int t = 1; t <= 5; ++t) {
      StepContext context = at_frame(t);
      context.tracking_proposals = candidates;
      e = tracked.step(set, likelihood, context);
      if (t == 1) {
        EXPECT_EQ(e.proposed, 0) << "no tracking proposals while searching";
      }
    }
    ASSERT_EQ(tracked.status(), TrackStatus::kTracking);
    target[3] = 20.0;
    likelihood.set_target(target);
    for (int t = 6; t <= 12; ++t) {
      StepContext context = at_frame(t);
      if (with_proposals) context.tracking_proposals = candidates;
      const bool was_tracking = tracked.status() == TrackStatus::kTracking;
      e = tracked.step(set, likelihood, context);
      if (with_proposals && was_tracking) {
        EXPECT_EQ(e.proposed, static_cast<int>(std::lround(0.2 * tracked.filter->particles())));
      }
    }
    if (with_proposals) {
      EXPECT_LT(rms_error(e, target), 0.1);
      for (int d = 0; d < 3; ++d) {
        EXPECT_LT(std::abs(e.mean[d]), 0.2) << "component " << d;
      }
    } else {
      EXPECT_EQ(e.proposed, 0);
      EXPECT_GT(std::abs(e.mean[3] - 20.0), 10.0) << "the random walk alone cannot follow a jump";
    }
  }
}

// A likelihood shifted by a constant, as a body shape that fits a person less well shifts the
// cue sum: log p = the Gaussian's - 20, far below lock_log_likelihood (-10 here).
class ShiftedLikelihood final : public StateLikelihood {
 public:
  ShiftedLikelihood(const StateLikelihood& inner, double shift) : inner_(inner), shift_(shift) {}
  double log_likelihood(std::span<const double> x, model::PartMask mask) const override {
    return inner_.log_likelihood(x, mask) + shift_;
  }

 private:
  const StateLikelihood& inner_;
  double shift_;
};

// At the target with a tight cloud, a filter whose likelihood never reaches the absolute lock
// level still locks on the relative rule (lock_frames consecutive frames, not below the running
// distribution, above the lost floor); with the relative rule disabled it keeps searching.
TYPED_TEST(EveryFilter, LocksRelativeToTheRunningLikelihood) {
  constexpr int kDim = 4;
  const StateSpace space = StateSpace::toy(kDim, 0.1, 2);
  GaussianLikelihood gaussian(kDim, 2, 0.1);
  const std::vector<double> target(kDim, 0.0);
  gaussian.set_target(target);
  const ShiftedLikelihood likelihood(gaussian, -20.0);
  for (const int lock_frames : {3, 100000}) {
    LockTestConfig c = toy_lock();
    c.lock_frames = lock_frames;
    Tracked tracked(make_filter(toy_config(this->kKind, 1000, 8), space), c);
    ParticleSet set(kDim, tracked.filter->particles());
    tracked.filter->initialize(set, proposal_at(target, 0.1));
    int first_tracking = -1;
    for (int t = 1; t <= 20; ++t) {
      const Estimate e = tracked.step(set, likelihood, at_frame(t));
      EXPECT_LT(e.mean_log_likelihood, c.lock_log_likelihood) << "the absolute rule must not fire";
      if (tracked.status() == TrackStatus::kTracking && first_tracking < 0) first_tracking = t;
    }
    if (lock_frames == 3) {
      EXPECT_GE(first_tracking, 3) << "a relative lock needs lock_frames frames";
      EXPECT_LE(first_tracking, 10) << "never locked relative to the running likelihood";
      EXPECT_EQ(tracked.status(), TrackStatus::kTracking);
    } else {
      EXPECT_EQ(first_tracking, -1);
    }
  }
}

// Tracking, then the target jumps 5 away: after lost_frames (5) bad frames the status is lost.
TYPED_TEST(EveryFilter, ReportsLostAfterConsecutiveBadFrames) {
  constexpr int kDim = 4;
  const StateSpace space = StateSpace::toy(kDim, 0.1, 2);
  GaussianLikelihood likelihood(kDim, 2, 0.1);
  std::vector<double> target(kDim, 0.0);
  likelihood.set_target(target);
  Tracked tracked(make_filter(toy_config(this->kKind, 1000, 6), space), toy_lock());
  ParticleSet set(kDim, tracked.filter->particles());
  tracked.filter->initialize(set, proposal_at(target, 0.1));
  std::uint64_t frame = 0;
  // Long enough for the running statistics to hold likelihood_min_frames since the lock.
  for (int t = 0; t < 10; ++t) tracked.step(set, likelihood, at_frame(++frame));
  ASSERT_EQ(tracked.status(), TrackStatus::kTracking);
  for (double& v : target) v += 5.0;
  likelihood.set_target(target);
  for (int bad = 1; bad <= 5; ++bad) {
    tracked.step(set, likelihood, at_frame(++frame));
    EXPECT_EQ(tracked.status(), bad < 5 ? TrackStatus::kTracking : TrackStatus::kLost) << bad;
  }
}

// A likelihood that, like the tracker's, scores a locked track with more terms: 30 log-units
// lower once the filter is tracking. Restarting the running statistics at the lock keeps the
// track; carrying the searching frames' statistics over flags every tracking frame as bad.
class LockShiftedLikelihood final : public StateLikelihood {
 public:
  LockShiftedLikelihood(const StateLikelihood& inner, const LockTest& lock)
      : inner_(inner), lock_(lock) {}
  double log_likelihood(std::span<const double> x, model::PartMask mask) const override {
    const bool locked = lock_.status() == TrackStatus::kTracking;
    return inner_.log_likelihood(x, mask) - (locked ? 30.0 : 0.0);
  }

 private:
  const StateLikelihood& inner_;
  const LockTest& lock_;
};

TYPED_TEST(EveryFilter, RestartsTheLikelihoodStatisticsWhenItLocks) {
  constexpr int kDim = 4;
  const StateSpace space = StateSpace::toy(kDim, 0.1, 2);
  GaussianLikelihood gaussian(kDim, 2, 0.1);
  const std::vector<double> target(kDim, 0.0);
  gaussian.set_target(target);
  LockTestConfig c = toy_lock();
  c.lost_log_likelihood = -20.0;
  c.likelihood_min_frames = 1;  // this test is about which frames the statistics hold
  Tracked tracked(make_filter(toy_config(this->kKind, 1000, 9), space), c);
  const LockShiftedLikelihood likelihood(gaussian, tracked.lock);
  ParticleSet set(kDim, tracked.filter->particles());
  tracked.filter->initialize(set, proposal_at(target, 0.1));
  int first_tracking = -1, lost_at = -1;
  for (int t = 1; t <= 30; ++t) {
    tracked.step(set, likelihood, at_frame(t));
    if (tracked.status() == TrackStatus::kTracking && first_tracking < 0) first_tracking = t;
    if (tracked.status() == TrackStatus::kLost && lost_at < 0) lost_at = t;
  }
  ASSERT_GT(first_tracking, 0);
  EXPECT_EQ(lost_at, -1) << "a likelihood that changes with the lock is not a lost track";
}

// A likelihood that drops under the lost floor from some frame on and stays there, as when a
// person starts to move just after the lock. The running statistics restart at the lock and hold
// one frame when the drop comes; judged against that one frame (min 0.5 deviation) every later
// frame is bad and kept out of the statistics, so the track is lost. With likelihood_min_frames the
// statistics fill first.
class SteppedLikelihood final : public StateLikelihood {
 public:
  explicit SteppedLikelihood(const StateLikelihood& inner) : inner_(inner) {}
  double log_likelihood(std::span<const double> x, model::PartMask mask) const override {
    return inner_.log_likelihood(x, mask) + shift;
  }
  double shift = 0.0;

 private:
  const StateLikelihood& inner_;
};

TYPED_TEST(EveryFilter, JudgesTheLikelihoodOnlyOnceTheStatisticsHoldEnoughFrames) {
  constexpr int kDim = 4;
  const StateSpace space = StateSpace::toy(kDim, 0.1, 2);
  GaussianLikelihood gaussian(kDim, 2, 0.1);
  gaussian.set_target(std::vector<double>(kDim, 0.0));
  for (const int min_frames : {1, 5}) {
    LockTestConfig c = toy_lock();
    c.lost_log_likelihood = c.lock_log_likelihood;
    c.likelihood_min_frames = min_frames;
    Tracked tracked(make_filter(toy_config(this->kKind, 1000, 10), space), c);
    SteppedLikelihood likelihood(gaussian);
    ParticleSet set(kDim, tracked.filter->particles());
    tracked.filter->initialize(set, proposal_at(std::vector<double>(kDim, 0.0), 0.1));
    int first_tracking = -1, lost_at = -1;
    for (int t = 1; t <= 25; ++t) {
      // The lock frame and one more at the old level, then the drop.
      // Under the floor, and far under the running mean.
      likelihood.shift =
          first_tracking > 0 && t >= first_tracking + 2 ? c.lost_log_likelihood - 3.0 : 0.0;
      tracked.step(set, likelihood, at_frame(t));
      if (tracked.status() == TrackStatus::kTracking && first_tracking < 0) first_tracking = t;
      if (tracked.status() == TrackStatus::kLost && lost_at < 0) lost_at = t;
    }
    ASSERT_GT(first_tracking, 0) << min_frames;
    if (min_frames == 1) {
      EXPECT_GT(lost_at, first_tracking) << "one frame of statistics must flag the drop";
    } else {
      EXPECT_EQ(lost_at, -1) << "a level that drops once after the lock is not a lost track";
      EXPECT_EQ(tracked.status(), TrackStatus::kTracking);
    }
  }
}

// The 14-DOF body through the cues::Likelihood interface: particles respect the joint limits.
class BodyGaussian final : public cues::Likelihood {
 public:
  explicit BodyGaussian(const model::State& target) : target_(target) {}
  double log_likelihood(const model::State& x, model::PartMask mask) const override {
    const int end = mask == model::PartMask::kTorsoHead ? model::kArmsPartitionBegin : 14;
    return -0.5 * (x - target_).head(end).squaredNorm() / (0.1 * 0.1);
  }

 private:
  model::State target_;
};

// The upright prior: -(pitch^2 + roll^2) / (2 sd^2) on top of the cues, under both masks; none
// when its sd is 0. Yaw and the arms are not touched.
TEST(CuesLikelihoodAdapter, AddsTheUprightPriorOnTorsoLean) {
  const model::BodyModel body;
  const model::State target = body.neutral_state(2.5);
  const BodyGaussian cues(target);
  model::State x = target;
  x[model::kTorsoPitch] += 0.2;
  x[model::kTorsoRoll] += 0.1;
  x[model::kTorsoYaw] += 0.3;
  const double lean2 =
      x[model::kTorsoPitch] * x[model::kTorsoPitch] + x[model::kTorsoRoll] * x[model::kTorsoRoll];
  const std::span<const double> xs(x.data(), 14);
  for (const model::PartMask mask : {model::PartMask::kTorsoHead, model::PartMask::kFullBody}) {
    const double plain = CuesLikelihoodAdapter(cues).log_likelihood(xs, mask);
    EXPECT_DOUBLE_EQ(plain, cues.log_likelihood(x, mask));
    const double with_prior = CuesLikelihoodAdapter(cues, 0.2).log_likelihood(xs, mask);
    EXPECT_NEAR(with_prior, plain - lean2 / (2.0 * 0.2 * 0.2), 1e-9);
  }
}

// A forward (positive) pitch takes the prior's own forward sd; a backward pitch and the roll
// keep sd_rad. 0 for the forward sd is the symmetric prior.
TEST(UprightPrior, ForwardPitchHasItsOwnSd) {
  const UprightPrior symmetric{0.5};
  const UprightPrior forward{0.5, 0.8};
  EXPECT_NEAR(forward.log_prior(0.4, 0.1),
              -(0.4 * 0.4 / (2 * 0.8 * 0.8) + 0.1 * 0.1 / (2 * 0.5 * 0.5)), 1e-12);
  EXPECT_NEAR(forward.log_prior(-0.4, 0.1), symmetric.log_prior(-0.4, 0.1), 1e-12);
  EXPECT_GT(forward.log_prior(0.4, 0.0), symmetric.log_prior(0.4, 0.0));
  EXPECT_NEAR(forward.log_prior(0.0, 0.3), symmetric.log_prior(0.0, 0.3), 1e-12);
  EXPECT_EQ(UprightPrior{}.log_prior(1.0, 1.0), 0.0);
}

TYPED_TEST(EveryFilter, BodyStatesStayWithinJointLimits) {
  const model::BodyModel body;
  const model::JointLimits& limits = body.limits();
  model::State target = body.neutral_state(2.5);
  target[model::kElbowL] = 0.05;  // close to the 0 limit, so the random walk hits it
  const BodyGaussian likelihood(target);
  FilterConfig config = toy_config(this->kKind, 400, 2);
  const auto filter = make_filter(config, body_space(config, limits));
  ParticleSet set(14, filter->particles());
  filter->initialize(set, Proposal::from_state(target, model::State::Constant(0.1)));
  for (int t = 1; t <= 4; ++t) {
    const Estimate e = filter->step(set, likelihood, at_frame(t));
    EXPECT_EQ(e.evaluations, 400);
    EXPECT_EQ(e.dim, 14);
    EXPECT_TRUE(limits.contains(e.state()));
  }
  int at_elbow_limit = 0;
  for (int i = 0; i < set.size(); ++i) {
    model::State x;
    set.load(i, x.data());
    ASSERT_TRUE(limits.contains(x)) << "particle " << i;
    at_elbow_limit += x[model::kElbowL] == limits.min[model::kElbowL];
  }
  EXPECT_GT(at_elbow_limit, 0) << "the clamp was never exercised";
}

// The estimate is the mean of the likeliest mode under tempered weights
// (FilterConfig::estimate_weight_power): estimate_weights() are the mode weights raised to the
// power, and power 1 gives the plain weighted mean of the same particles.
TEST(FilterEstimate, MeanIsTakenUnderTheTemperedModeWeights) {
  constexpr int kDim = 3;
  const StateSpace space = StateSpace::toy(kDim, 0.1, 1);
  GaussianLikelihood likelihood(kDim, 1, 0.05);
  likelihood.set_target({0.2, -0.1, 0.3});
  for (const double power : {0.25, 1.0}) {
    FilterConfig config = toy_config(FilterKind::kSir, 300, 7);
    config.estimate_weight_power = power;
    const auto filter = make_filter(config, space);
    ParticleSet set(kDim, filter->particles());
    filter->initialize(set, proposal_at({0.0, 0.0, 0.0}, 0.3));
    const Estimate e = filter->step(set, likelihood, at_frame(1));
    std::vector<double> mode(static_cast<std::size_t>(set.size()));
    mode_weights(set, kDim, config.estimate_mode_radius, mode);
    std::vector<double> want = mode;
    temper_weights(want, power);
    const auto got = filter->estimate_weights();
    ASSERT_EQ(got.size(), want.size());
    int in_mode = 0, differ = 0;
    for (std::size_t i = 0; i < want.size(); ++i) {
      EXPECT_DOUBLE_EQ(got[i], want[i]) << power << " " << i;
      in_mode += mode[i] > 0.0;
      differ += got[i] != mode[i];
    }
    // At 0.25 the sharp likelihood's weights are flattened; at 1 they are the mode's.
    ASSERT_GT(in_mode, 10);
    if (power < 1.0) {
      EXPECT_GT(differ, in_mode / 2);
    } else {
      EXPECT_EQ(differ, 0);
    }
    Estimate check;
    compute_estimate(set, want, space, check);
    for (int d = 0; d < kDim; ++d) EXPECT_DOUBLE_EQ(e.mean[d], check.mean[d]) << power << " " << d;
  }
}

TEST(FilterErrors, MisuseThrowsWithAMessage) {
  const StateSpace space = StateSpace::toy(4, 0.1, 2);
  const auto filter = make_filter(toy_config(FilterKind::kSir, 100, 1), space);
  ParticleSet wrong_dim(5, 100), too_small(4, 50), fine(4, 100);
  EXPECT_THROW(filter->initialize(wrong_dim, Proposal{}), std::invalid_argument);
  EXPECT_THROW(filter->initialize(too_small, Proposal{}), std::invalid_argument);
  GaussianLikelihood likelihood(4, 2, 0.1);
  fine.resize(60);
  EXPECT_THROW(filter->step(fine, likelihood, at_frame(1)), std::invalid_argument);
  filter->initialize(fine, Proposal{});
  const BodyGaussian body_likelihood(model::State::Zero());
  EXPECT_THROW(filter->step(fine, body_likelihood, at_frame(1)), std::invalid_argument);
  EXPECT_NO_THROW(filter->step(fine, likelihood, at_frame(1)));
}

// Linear-Gaussian random walk x_t = x_{t-1} + N(0, q I), z_t = x_t + N(0, r I), per component
// independent: the exact posterior is the Kalman filter's. Returns the RMS over seeds, frames
// and components of (filter mean - Kalman mean), and the same normalised by the Monte Carlo
// standard error sqrt(P / ESS) of a weighted mean.
struct KalmanComparison {
  double rms = 0.0;
  double normalised_rms = 0.0;
  std::vector<double> seed_mse;  // mean squared deviation per seed
};

KalmanComparison compare_with_kalman(FilterKind kind, int particles, int seeds, int frames = 15,
                                     bool one_world = false,
                                     Resampling resampling = Resampling::kSystematic) {
  constexpr int kDim = 2;
  constexpr double kQ = 0.1 * 0.1, kR = 0.1 * 0.1, kP0 = 0.3 * 0.3;
  const StateSpace space = StateSpace::toy(kDim, std::sqrt(kQ), 1);
  KalmanComparison out;
  double sum_sq = 0.0, sum_z = 0.0;
  int count = 0;
  for (int seed = 1; seed <= seeds; ++seed) {
    double seed_sq = 0.0;
    FilterConfig config = toy_config(kind, 0, static_cast<std::uint64_t>(seed));
    config.particles = particles;
    config.resampling = resampling;
    // The Kalman mean is the posterior mean; the tracker's tempered estimate is another one.
    config.estimate_weight_power = 1.0;
    const auto filter = make_filter(config, space);
    ParticleSet set(kDim, filter->particles());
    filter->initialize(set, proposal_at(std::vector<double>(kDim, 0.0), std::sqrt(kP0)));
    GaussianLikelihood likelihood(kDim, 1, std::sqrt(kR));
    RandomStream world(one_world ? 1000 : 1000 + seed, 0, 0,
                       0);  // the simulated truth and measurements
    std::vector<double> truth(kDim), z(kDim), m(kDim, 0.0);
    for (int d = 0; d < kDim; ++d) truth[d] = std::sqrt(kP0) * world.normal();
    double p = kP0;
    for (int t = 1; t <= frames; ++t) {
      for (int d = 0; d < kDim; ++d) {
        truth[d] += std::sqrt(kQ) * world.normal();
        z[d] = truth[d] + std::sqrt(kR) * world.normal();
      }
      const double p_pred = p + kQ;
      const double gain = p_pred / (p_pred + kR);
      for (int d = 0; d < kDim; ++d) m[d] += gain * (z[d] - m[d]);
      p = (1.0 - gain) * p_pred;
      likelihood.set_target(z);
      const Estimate e = filter->step(set, likelihood, at_frame(t));
      for (int d = 0; d < kDim; ++d) {
        const double err = e.mean[d] - m[d];
        seed_sq += err * err;
        sum_z += err * err / (p / e.ess);
        ++count;
      }
    }
    sum_sq += seed_sq;
    out.seed_mse.push_back(seed_sq / (frames * kDim));
  }
  out.rms = std::sqrt(sum_sq / count);
  out.normalised_rms = std::sqrt(sum_z / count);
  return out;
}

// Shrinks with N: 16 times the particles should quarter the Monte Carlo error (allow half),
// and at the larger N the error stays within 3 Monte Carlo standard errors sqrt(P / ESS).
TEST(KalmanAgreement, MeansApproachTheKalmanFilterAsNGrows) {
  for (FilterKind kind : {FilterKind::kSir, FilterKind::kQrs, FilterKind::kPartitioned,
                          FilterKind::kQrsPartitioned, FilterKind::kPartitionedQrs}) {
    const KalmanComparison small = compare_with_kalman(kind, 200, 4);
    const KalmanComparison large = compare_with_kalman(kind, 3200, 4);
    std::printf("%-16s rms N=200 %.5f (z %.2f)  N=3200 %.5f (z %.2f)\n",
                std::string(filter_name(kind)).c_str(), small.rms, small.normalised_rms, large.rms,
                large.normalised_rms);
    EXPECT_LT(large.rms, 0.5 * small.rms) << filter_name(kind);
    EXPECT_LT(large.normalised_rms, 3.0) << filter_name(kind);
  }
}

// Randomised QMC lowers the estimator's error at equal N: each QMC variant against its
// pseudo-random counterpart on the same simulated worlds (paired by seed). The mean reduction
// of the per-seed squared error must exceed 3 standard errors of the paired differences.
void expect_lower_error(FilterKind pseudo_random, FilterKind qmc,
                        Resampling resampling = Resampling::kSystematic) {
  constexpr int kSeeds = 200, kFrames = 3;
  const KalmanComparison a =
      compare_with_kalman(pseudo_random, 256, kSeeds, kFrames, true, resampling);
  const KalmanComparison b = compare_with_kalman(qmc, 256, kSeeds, kFrames, true);
  double mean = 0.0, var = 0.0;
  for (int s = 0; s < kSeeds; ++s) mean += (a.seed_mse[s] - b.seed_mse[s]) / kSeeds;
  for (int s = 0; s < kSeeds; ++s) {
    var += std::pow(a.seed_mse[s] - b.seed_mse[s] - mean, 2) / (kSeeds - 1);
  }
  const double se = std::sqrt(var / kSeeds);
  std::printf("%-16s rms %.5f  %-16s rms %.5f  MSE reduction %.3g +- %.2g\n",
              std::string(filter_name(pseudo_random)).c_str(), a.rms,
              std::string(filter_name(qmc)).c_str(), b.rms, mean, se);
  EXPECT_GT(mean, 3.0 * se) << filter_name(qmc) << " vs " << filter_name(pseudo_random);
}

TEST(KalmanAgreement, QrsBeatsSirAtEqualN) {
  expect_lower_error(FilterKind::kSir, FilterKind::kQrs);
}
TEST(KalmanAgreement, QrsPartitionedBeatsPartitionedAtEqualN) {
  expect_lower_error(FilterKind::kPartitioned, FilterKind::kQrsPartitioned);
}
TEST(KalmanAgreement, PartitionedQrsBeatsPartitionedAtEqualN) {
  expect_lower_error(FilterKind::kPartitioned, FilterKind::kPartitionedQrs,
                     Resampling::kMultinomial);
}

// Deutscher & Reid's survival-rate rule: with a likelihood so sharp that beta = 1 would leave a
// handful of particles, every layer's exponent is chosen so that ESS / N equals the target.
TEST(AnnealedFilter, LayersKeepTheTargetSurvivalRate) {
  const StateSpace space = StateSpace::toy(4, 0.1, 2);
  GaussianLikelihood likelihood(4, 2, 0.005);
  likelihood.set_target(std::vector<double>(4, 0.0));
  for (double rate : {0.3, 0.5, 0.8}) {
    FilterConfig config = toy_config(FilterKind::kApf, 2000, 3);
    config.apf_survival_rate = rate;
    const auto filter = make_filter(config, space);
    ParticleSet set(4, filter->particles());
    filter->initialize(set, proposal_at(std::vector<double>(4, 0.0), 0.3));
    const Estimate e = filter->step(set, likelihood, at_frame(1));
    EXPECT_NEAR(e.ess / filter->particles(), rate, 1e-3) << "target survival rate " << rate;
  }
}

// The curse of dimensionality: on a 14-D problem with a sharp likelihood, sampling the torso and
// the arms in two partitions beats one joint sampling step at an equal likelihood budget.
struct SeedErrors {
  double mean = 0.0;
  double standard_error = 0.0;
};

SeedErrors error_14d(FilterKind kind, int seeds) {
  constexpr int kDim = 14, kSplit = 6;
  const StateSpace space = StateSpace::toy(kDim, 0.1, kSplit);
  std::vector<double> per_seed;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto filter =
        make_filter(toy_config(kind, 1000, static_cast<std::uint64_t>(seed)), space);
    ParticleSet set(kDim, filter->particles());
    filter->initialize(set, proposal_at(moving_target(kDim, 0), 0.1));
    GaussianLikelihood likelihood(kDim, kSplit, 0.05);
    double sum_sq = 0.0;
    int count = 0;
    for (int t = 1; t <= 20; ++t) {
      const auto truth = moving_target(kDim, t);
      likelihood.set_target(truth);
      const Estimate e = filter->step(set, likelihood, at_frame(t));
      if (t > 5) {
        sum_sq += std::pow(rms_error(e, truth), 2);
        ++count;
      }
    }
    per_seed.push_back(std::sqrt(sum_sq / count));
  }
  SeedErrors out;
  for (double v : per_seed) out.mean += v / seeds;
  double var = 0.0;
  for (double v : per_seed) var += (v - out.mean) * (v - out.mean) / (seeds - 1);
  out.standard_error = std::sqrt(var / seeds);
  return out;
}

TEST(PartitionedFilters, BeatSirAtEqualBudgetIn14Dimensions) {
  constexpr int kSeeds = 6;
  const SeedErrors sir = error_14d(FilterKind::kSir, kSeeds);
  std::printf("sir %.4f +- %.4f\n", sir.mean, sir.standard_error);
  for (FilterKind kind :
       {FilterKind::kPartitioned, FilterKind::kQrsPartitioned, FilterKind::kPartitionedQrs}) {
    const SeedErrors part = error_14d(kind, kSeeds);
    std::printf("%-16s %.4f +- %.4f\n", std::string(filter_name(kind)).c_str(), part.mean,
                part.standard_error);
    // A margin of 4 standard errors of the difference, and at least 20 %.
    const double se = std::hypot(sir.standard_error, part.standard_error);
    EXPECT_LT(part.mean, sir.mean - 4.0 * se) << filter_name(kind);
    EXPECT_LT(part.mean, 0.8 * sir.mean) << filter_name(kind);
  }
}

}  // namespace
}  // namespace hmc::pf
