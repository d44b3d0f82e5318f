#include "pf/filters/filter.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pf/core/resampling.h"
#include "pf/filters/filter_base.h"

namespace hmc::pf {
namespace {

constexpr std::size_t kGrain = 16;

template <typename Body>
void for_each_particle(int n, Body body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, n, kGrain), [&](const tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) body(i);
  });
}

int sobol_dim_for(const StateSpace& space) {
  // QRS needs one more dimension than the state for the parent selection.
  return std::min(kSobolMaxDim, space.dim + 1);
}

}  // namespace

FilterBase::FilterBase(const FilterConfig& config, const StateSpace& space, int layers)
    : config_(config), space_(space), layers_(layers), sobol_(sobol_dim_for(space)) {
  config_.validate();
  space_.validate();
  if (space_.dim + 1 > kSobolMaxDim) {
    throw std::invalid_argument("Filter: state dimension " + std::to_string(space_.dim) +
                                " exceeds what the Sobol tables support (" +
                                std::to_string(kSobolMaxDim - 1) + ")");
  }
  n_ = config_.budget > 0 ? config_.budget / layers_ : config_.particles;
  if (n_ < 2) throw config::ConfigError("budget: fewer than 2 particles per layer");
  ancestors_.assign(n_, 0);
  counts_.assign(n_, 0);
  ranks_.assign(n_, 0);
  cumulative_.assign(n_, 0.0);
  log_w_.assign(n_, 0.0);
  estimate_weights_.assign(n_, 1.0 / n_);
}

void FilterBase::do_initialize(ParticleSet& set, const Proposal& prior, std::uint64_t frame) {
  const int dim = space_.dim;
  if (set.dim() != dim) {
    throw std::invalid_argument("Filter::initialize: the particle set has dimension " +
                                std::to_string(set.dim()) + ", the filter's space " +
                                std::to_string(dim));
  }
  if (set.capacity() < n_) {
    throw std::invalid_argument("Filter::initialize: the set holds " +
                                std::to_string(set.capacity()) + " particles, the filter needs " +
                                std::to_string(n_) + "; construct it with particles()");
  }
  set.resize(n_);
  const bool qmc = uses_qmc();
  const SobolScramble scramble(
      dim, RandomStream(config_.seed, frame, kPopulation, stream_stage(StreamKind::kInit, 0)));
  for_each_particle(n_, [&](int i) {
    RandomStream rng(config_.seed, frame, static_cast<std::uint32_t>(i),
                     stream_stage(StreamKind::kInit, 0));
    for (int d = 0; d < dim; ++d) {
      const double z =
          qmc ? scramble.normal(sobol_, static_cast<std::uint32_t>(i), d) : rng.normal();
      set.x(d, i) = space_.constrain(d, prior.mean[d] + prior.spread[d] * z);
    }
  });
  set.set_uniform_weights();
  std::fill(estimate_weights_.begin(), estimate_weights_.end(), 1.0 / n_);
  for (double& v : set.log_likelihoods()) v = 0.0;
  for (double& v : set.partial_log_likelihoods()) v = 0.0;
}

Estimate FilterBase::do_step(ParticleSet& set, const StateLikelihood& likelihood,
                             const StepContext& context) {
  if (set.dim() != space_.dim || set.size() != n_) {
    throw std::invalid_argument("Filter::step: the set has " + std::to_string(set.size()) +
                                " particles of dimension " + std::to_string(set.dim()) +
                                ", the filter needs " + std::to_string(n_) + " of dimension " +
                                std::to_string(space_.dim) + "; call initialize() first");
  }
  const std::int64_t before = total_evaluations_;
  const int injected = reinitialise(set, context);
  const int proposed = propose_while_tracking(set, context);
  run(set, likelihood, context);
  Estimate e;
  mode_weights(set, std::min(3, space_.dim), config_.estimate_mode_radius, estimate_weights_);
  temper_weights(estimate_weights_, config_.estimate_weight_power);
  compute_estimate(set, estimate_weights_, space_, e);
  e.evaluations = total_evaluations_ - before;
  e.particles = n_;
  e.layers = layers_;
  e.reinitialised = injected;
  e.proposed = proposed;
  return e;
}

Estimate Filter::step(ParticleSet& set, const cues::Likelihood& likelihood,
                      const StepContext& context) {
  if (space().dim != model::kStateDim) {
    throw std::invalid_argument(
        "Filter::step: a cues::Likelihood needs the 14-DOF body space; "
        "build the filter with body_space()");
  }
  const CuesLikelihoodAdapter adapter(likelihood, config().upright_prior());
  return step(set, adapter, context);
}

namespace {

// Slot of the j-th of k injected particles among n: evenly spaced from offset / k on, so which
// particles are replaced does not depend on the weights.
int injected_slot(int j, int n, int k, int offset) {
  return static_cast<int>((static_cast<std::int64_t>(j) * n + offset) / k);
}

}  // namespace

int FilterBase::share_of_particles(double share) const {
  return share <= 0.0 ? 0 : std::min(n_, static_cast<int>(std::lround(share * n_)));
}

void FilterBase::draw_from(ParticleSet& set, std::span<const Proposal> candidates, int k,
                           int offset, StreamKind kind, bool masked, std::uint64_t frame) const {
  const int candidate_count = static_cast<int>(candidates.size());
  for_each_particle(k, [&](int j) {
    const int i = injected_slot(j, n_, k, offset);
    const Proposal& p = candidates[j % candidate_count];
    RandomStream rng(config_.seed, frame, static_cast<std::uint32_t>(i), stream_stage(kind, 0));
    for (int d = 0; d < space_.dim; ++d) {
      if (!masked || ((p.dims_mask >> d) & 1u)) {
        set.x(d, i) = space_.constrain(d, p.mean[d] + p.spread[d] * rng.normal());
      }
    }
  });
}

int FilterBase::reinitialise(ParticleSet& set, const StepContext& context) {
  if (context.status == TrackStatus::kTracking || context.proposals.empty()) return 0;
  const int k = share_of_particles(config_.reinit_share);
  if (k == 0) return 0;
  draw_from(set, context.proposals, k, n_ / 2, StreamKind::kReinit, false, context.frame);
  // A proposed particle gets the average weight, so resampling keeps about one copy of each.
  auto w = set.weights();
  for (int j = 0; j < k; ++j) w[injected_slot(j, n_, k, n_ / 2)] = 1.0 / n_;
  double sum = 0.0;
  for (double v : w) sum += v;
  for (double& v : w) v /= sum;
  return k;
}

int FilterBase::propose_while_tracking(ParticleSet& set, const StepContext& context) {
  if (context.status != TrackStatus::kTracking || context.tracking_proposals.empty()) return 0;
  const int k = share_of_particles(config_.tracking_proposal_share);
  if (k == 0) return 0;
  // Slots offset from the re-initialisation ones; each particle keeps its weight, since only
  // some of its components move.
  draw_from(set, context.tracking_proposals, k, n_ / 4, StreamKind::kTrackingProposal, true,
            context.frame);
  return k;
}

void FilterBase::evaluate(const ParticleSet& set, const StateLikelihood& likelihood,
                          model::PartMask mask, std::span<double> out) {
  const int dim = space_.dim;
  for_each_particle(n_, [&](int i) {
    double x[kMaxDim];
    set.load(i, x);
    const double ll = likelihood.log_likelihood(std::span<const double>(x, dim), mask);
    out[i] = std::isnan(ll) ? -std::numeric_limits<double>::infinity() : ll;
  });
  total_evaluations_ += n_;
}

void FilterBase::resample(ParticleSet& set, std::uint64_t frame, int layer) {
  RandomStream rng(config_.seed, frame, kPopulation, stream_stage(StreamKind::kResample, layer));
  if (config_.resampling == Resampling::kSystematic) {
    systematic_resample(set.weights(), rng, ancestors_);
  } else {
    multinomial_resample(set.weights(), rng, ancestors_);
  }
  set.gather(ancestors_);
}

void FilterBase::diffuse(ParticleSet& set, std::uint64_t frame, int layer, int begin, int end,
                         double scale) {
  for_each_particle(n_, [&](int i) {
    RandomStream rng(config_.seed, frame, static_cast<std::uint32_t>(i),
                     stream_stage(StreamKind::kNoise, layer));
    double z[kMaxDim];
    for (int d = begin; d < end; ++d) z[d - begin] = rng.normal();
    random_walk(set, i, space_, begin, end, z, scale);
  });
}

void FilterBase::qmc_resample_diffuse(ParticleSet& set, std::uint64_t frame, int layer, int begin,
                                      int end) {
  const int dims = 1 + end - begin;
  const SobolScramble scramble(
      dims, RandomStream(config_.seed, frame, kPopulation, stream_stage(StreamKind::kQmc, layer)));
  const auto w = set.weights();
  double cum = 0.0;
  for (int j = 0; j < n_; ++j) cumulative_[j] = (cum += w[j]);
  for_each_particle(n_, [&](int i) {
    ancestors_[i] = find_in_cumulative(
        cumulative_, cum * scramble.uniform(sobol_, static_cast<std::uint32_t>(i), 0));
  });
  set.gather(ancestors_);
  for_each_particle(n_, [&](int i) {
    double z[kMaxDim];
    for (int d = begin; d < end; ++d) {
      z[d - begin] = scramble.normal(sobol_, static_cast<std::uint32_t>(i), 1 + d - begin);
    }
    random_walk(set, i, space_, begin, end, z, 1.0);
  });
}

void FilterBase::table1_resample_diffuse(ParticleSet& set, std::uint64_t frame, int layer,
                                         int begin, int end) {
  // Step 5: multinomial counts C_j.
  RandomStream rng(config_.seed, frame, kPopulation, stream_stage(StreamKind::kResample, layer));
  multinomial_counts(set.weights(), n_, rng, counts_);
  int i = 0;
  for (int j = 0; j < n_; ++j) {
    for (int k = 0; k < counts_[j]; ++k, ++i) {
      ancestors_[i] = j;
      ranks_[i] = k;
    }
  }
  set.gather(ancestors_);
  // Steps 6-8: a randomised Sobol sequence of size C_j per parent j, its own scrambling each.
  const int dims = end - begin;
  for_each_particle(n_, [&](int p) {
    const SobolScramble scramble(
        dims, RandomStream(config_.seed, frame, static_cast<std::uint32_t>(ancestors_[p]),
                           stream_stage(StreamKind::kQmc, layer)));
    double z[kMaxDim];
    for (int d = 0; d < dims; ++d) {
      z[d] = scramble.normal(sobol_, static_cast<std::uint32_t>(ranks_[p]), d);
    }
    random_walk(set, p, space_, begin, end, z, 1.0);
  });
}

void FilterBase::run_partitioned(ParticleSet& set, const StateLikelihood& likelihood,
                                 const StepContext& context, bool qmc_population, bool table1) {
  const int split = space_.partition_split;
  const int bounds[3] = {0, split, space_.dim};
  for (int m = 0; m < 2; ++m) {
    if (table1) {
      table1_resample_diffuse(set, context.frame, m, bounds[m], bounds[m + 1]);
    } else if (qmc_population) {
      qmc_resample_diffuse(set, context.frame, m, bounds[m], bounds[m + 1]);
    } else {
      resample(set, context.frame, m);
      diffuse(set, context.frame, m, bounds[m], bounds[m + 1], 1.0);
    }
    if (m == 0) {
      auto pll = set.partial_log_likelihoods();
      evaluate(set, likelihood, model::PartMask::kTorsoHead, pll);
      normalize_log_weights(pll, set.weights());
    } else {
      auto ll = set.log_likelihoods();
      evaluate(set, likelihood, model::PartMask::kFullBody, ll);
      const auto pll = set.partial_log_likelihoods();
      for (int i = 0; i < n_; ++i) {
        // -inf - -inf would be NaN: a particle the torso mask rejected keeps weight 0.
        log_w_[i] =
            std::isfinite(pll[i]) ? ll[i] - pll[i] : -std::numeric_limits<double>::infinity();
      }
      normalize_log_weights(log_w_, set.weights());
    }
  }
}

namespace {

class SirFilter final : public FilterBase {
 public:
  SirFilter(const FilterConfig& c, const StateSpace& s) : FilterBase(c, s, 1) {}

 protected:
  void run(ParticleSet& set, const StateLikelihood& lik, const StepContext& ctx) override {
    resample(set, ctx.frame, 0);
    diffuse(set, ctx.frame, 0, 0, space_.dim, 1.0);
    evaluate(set, lik, model::PartMask::kFullBody, set.log_likelihoods());
    normalize_log_weights(set.log_likelihoods(), set.weights());
  }
};

class QrsFilter final : public FilterBase {
 public:
  QrsFilter(const FilterConfig& c, const StateSpace& s) : FilterBase(c, s, 1) {}

 protected:
  bool uses_qmc() const override { return true; }
  void run(ParticleSet& set, const StateLikelihood& lik, const StepContext& ctx) override {
    qmc_resample_diffuse(set, ctx.frame, 0, 0, space_.dim);
    evaluate(set, lik, model::PartMask::kFullBody, set.log_likelihoods());
    normalize_log_weights(set.log_likelihoods(), set.weights());
  }
};

class PartitionedFilter final : public FilterBase {
 public:
  PartitionedFilter(const FilterConfig& c, const StateSpace& s, bool qmc_population, bool table1)
      : FilterBase(c, s, 2), qmc_population_(qmc_population), table1_(table1) {}

 protected:
  bool uses_qmc() const override { return qmc_population_ || table1_; }
  void run(ParticleSet& set, const StateLikelihood& lik, const StepContext& ctx) override {
    run_partitioned(set, lik, ctx, qmc_population_, table1_);
  }

 private:
  bool qmc_population_;
  bool table1_;
};

class AnnealedFilter final : public FilterBase {
 public:
  AnnealedFilter(const FilterConfig& c, const StateSpace& s) : FilterBase(c, s, c.apf_layers) {}

 protected:
  void run(ParticleSet& set, const StateLikelihood& lik, const StepContext& ctx) override {
    double scale = 1.0;
    for (int l = 0; l < layers_; ++l) {
      // Layer 0 applies the dynamics to the previous posterior; later layers diffuse the
      // re-weighted cloud with shrinking noise.
      resample(set, ctx.frame, l);
      diffuse(set, ctx.frame, l, 0, space_.dim, scale);
      evaluate(set, lik, model::PartMask::kFullBody, set.log_likelihoods());
      const double alpha = anneal(set);
      scale *= std::sqrt(alpha);
    }
  }

 private:
  // Sets the weights to exp(beta * ll) normalised, with beta from the survival-rate rule, and
  // returns the achieved survival rate ESS / N.
  double anneal(ParticleSet& set) {
    const auto ll = set.log_likelihoods();
    const auto w = set.weights();
    const double target = config_.apf_survival_rate;
    auto rate = [&](double beta) {
      for (int i = 0; i < n_; ++i) log_w_[i] = beta * ll[i];
      normalize_log_weights(log_w_, w);
      return effective_sample_size(w) / n_;
    };
    double beta = config_.apf_max_beta;
    double r = rate(beta);
    if (r < target) {
      // ESS falls as beta grows; bisect on log(beta) down to 1e-9 of the maximum.
      double lo = std::log(config_.apf_max_beta * 1e-9);
      double hi = std::log(config_.apf_max_beta);
      for (int it = 0; it < 40; ++it) {
        const double mid = 0.5 * (lo + hi);
        (rate(std::exp(mid)) >= target ? lo : hi) = mid;
      }
      beta = std::exp(lo);
      r = rate(beta);
    }
    return r;
  }
};

}  // namespace

std::unique_ptr<Filter> make_filter(const FilterConfig& config, const StateSpace& space) {
  switch (config.filter) {
    case FilterKind::kSir:
      return std::make_unique<SirFilter>(config, space);
    case FilterKind::kQrs:
      return std::make_unique<QrsFilter>(config, space);
    case FilterKind::kPartitioned:
      return std::make_unique<PartitionedFilter>(config, space, false, false);
    case FilterKind::kQrsPartitioned:
      return std::make_unique<PartitionedFilter>(config, space, true, false);
    case FilterKind::kPartitionedQrs:
      return std::make_unique<PartitionedFilter>(config, space, false, true);
    case FilterKind::kApf:
      return std::make_unique<AnnealedFilter>(config, space);
  }
  throw config::ConfigError("filter: unknown kind");
}

std::unique_ptr<Filter> make_filter(std::string_view name, const FilterConfig& config,
                                    const StateSpace& space) {
  FilterConfig c = config;
  c.filter = config::parse_enum(name, kFilterNames, "filter");
  return make_filter(c, space);
}

StateSpace body_space(const FilterConfig& config, const model::JointLimits& limits) {
  std::array<double, model::kStateDim> sigma{};
  for (int d = 0; d < model::kStateDim; ++d) {
    sigma[d] = !config.sigma.empty() ? config.sigma[d]
               : model::is_angle(d)  ? config.sigma_rotation_rad
                                     : config.sigma_translation_m;
  }
  return StateSpace::body(sigma, limits, config.partition_split);
}

}  // namespace hmc::pf
