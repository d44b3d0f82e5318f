// The particle filters behind one interface, and the factory by name.
//
//   sir              SIR / CONDENSATION: resample, random walk, weight by the full likelihood.
//   qrs              CONDENSATION with randomised-QMC sampling (Guo & Wang): one scrambled Sobol
//                    point per particle in 1 + dim dimensions; the first coordinate picks the
//                    parent through the cumulative weights, the rest are the Gaussian noise.
//   partitioned      MacCormick & Isard: per partition, resample, diffuse that partition, weight
//                    (partition 1 with PartMask::kTorsoHead, partition 2 with kFullBody).
//   qrs-partitioned  partitioned, each partition sampled like qrs over the whole population.
//   partitioned-qrs  the paper's Table I: per partition, multinomial counts C_j per parent and a
//                    randomised Sobol sequence of size C_j per parent through its dynamics.
//   apf              Deutscher & Reid's annealed particle filter: apf_layers layers, exponent
//                    beta chosen per layer by the survival-rate rule (ESS / N = alpha), noise
//                    scaled by sqrt of the product of the survival rates so far.
//
// Partitioned weighting: the second partition's weight is l_full(x) / l_torso(x) (MacCormick &
// Isard's weighted-resampling correction). Table I writes tau_M ∝ l_M; with l_M the full-model
// likelihood that would count the torso term twice, since resampling by l_torso already
// concentrated the torso.
//
// Cost: every filter spends particles() * layers() likelihood evaluations per step (layers: 1 for
// sir and qrs, 2 for the partitioned ones, apf_layers for apf); FilterConfig::budget sets
// particles() from it so that comparisons are at equal cost.
//
// Randomness: every draw comes from a RandomStream keyed by (seed, frame, particle, stage), the
// likelihood and dynamics run in tbb::parallel_for over particles, and every reduction is serial
// in particle order, so a step is bit-identical for any thread count. Run it inside a
// tbb::task_arena to bound the threads.
//
// Runtime dimension: a filter works on the StateSpace it was built with (the 14-DOF body via
// body_space(), or a toy model in tests); the partition boundary is StateSpace::partition_split.
//
// Thread-safety: a Filter is thread-compatible (one step at a time, it keeps scratch); it calls
// the likelihood concurrently from TBB workers. Nothing allocates in step(). The
// implementations live in filter_base.h / filter.cc and are not part of this API.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "cues/likelihood.h"
#include "model/state.h"
#include "pf/core/estimate.h"
#include "pf/core/particle_set.h"
#include "pf/core/state_space.h"
#include "pf/filters/filter_config.h"
#include "pf/filters/likelihood.h"

namespace hmc::pf {

/// Per-step inputs.
struct StepContext {
  /// Frame index; keys the random streams (use the frame's seq).
  std::uint64_t frame = 0;
  /// The track's status before this step, as the track monitor's lock test (pf::LockTest) judged
  /// the last one: it chooses between re-seeding from `proposals` (searching, lost) and drawing
  /// from `tracking_proposals` (tracking).
  TrackStatus status = TrackStatus::kSearching;
  /// Candidate states from the detectors; while the track is searching or lost, a share
  /// (FilterConfig::reinit_share) of the particles is drawn from them, round-robin. May be empty.
  std::span<const Proposal> proposals;
  /// Partial candidates (Proposal::dims_mask, e.g. one arm reaching a detected hand) used while
  /// tracking: a share (FilterConfig::tracking_proposal_share) of the particles gets the masked
  /// components redrawn from them, round-robin, keeping its other components and its weight.
  /// May be empty.
  std::span<const Proposal> tracking_proposals;
};

/// One particle filter. Typical use:
///
///   auto filter = make_filter(config, body_space(config, body.limits()));
///   ParticleSet set(model::kStateDim, filter->particles());
///   filter->initialize(set, Proposal::from_state(prior_mean, prior_spread));
///   LockTest lock(lock_config);
///   for each frame:
///     Estimate e = filter->step(set, likelihood, {.frame = seq, .status = lock.status(),
///                                                 .proposals = p});
///     lock.update(e);
class Filter {
 public:
  virtual ~Filter() = default;

  virtual const FilterConfig& config() const = 0;
  virtual const StateSpace& space() const = 0;
  FilterKind kind() const { return config().filter; }
  /// The config and command-line name ("sir", "qrs", ...).
  std::string_view name() const { return filter_name(kind()); }
  /// Particles per layer, count.
  virtual int particles() const = 0;
  /// Likelihood batches per step, count.
  virtual int layers() const = 0;
  /// Likelihood evaluations per step (particles() * layers(); budget within 1 %), count.
  std::int64_t evaluations_per_step() const {
    return static_cast<std::int64_t>(particles()) * layers();
  }
  /// Likelihood evaluations since construction, count.
  virtual std::int64_t total_evaluations() const = 0;
  /// The normalised weights, one per particle, the last step's mean was taken under: the set's
  /// weights restricted to its likeliest mode (FilterConfig::estimate_mode_radius) and tempered
  /// (FilterConfig::estimate_weight_power). Valid until the next step or initialize().
  virtual std::span<const double> estimate_weights() const = 0;

  /// Sizes `set` to particles() (its capacity must suffice) and draws it from the prior
  /// N(mean, diag(spread^2)) constrained to the limits (randomised Sobol for the QMC filters,
  /// Table I step 1), uniform weights. Throws
  /// std::invalid_argument for a set of the wrong dimension or too small a capacity.
  void initialize(ParticleSet& set, const Proposal& prior, std::uint64_t frame = 0) {
    do_initialize(set, prior, frame);
  }

  /// One frame: optional re-initialisation from context.proposals, the filter's sampling and
  /// weighting (exactly evaluations_per_step() likelihood calls) and the estimate. The status is
  /// not the filter's: the caller judges the estimate (pf::LockTest) and passes the status in
  /// the next context. `set` must come from initialize(). Throws std::invalid_argument otherwise.
  Estimate step(ParticleSet& set, const StateLikelihood& likelihood, const StepContext& context) {
    return do_step(set, likelihood, context);
  }
  /// The same against the 14-DOF cues likelihood (the space must be the body's).
  Estimate step(ParticleSet& set, const cues::Likelihood& likelihood, const StepContext& context);

 private:
  virtual void do_initialize(ParticleSet& set, const Proposal& prior, std::uint64_t frame) = 0;
  virtual Estimate do_step(ParticleSet& set, const StateLikelihood& likelihood,
                           const StepContext& context) = 0;
};

/// Builds a filter by kind (config.filter). Throws config::ConfigError for a config the filter
/// cannot run (e.g. a budget smaller than its layers), std::invalid_argument for a bad space.
std::unique_ptr<Filter> make_filter(const FilterConfig& config, const StateSpace& space);
/// The same with the filter named ("sir", "qrs", ...) overriding config.filter.
std::unique_ptr<Filter> make_filter(std::string_view name, const FilterConfig& config,
                                    const StateSpace& space);

/// The 14-DOF body's state space from the config's sigmas and partition split and the model's
/// joint limits.
StateSpace body_space(const FilterConfig& config, const model::JointLimits& limits);

}  // namespace hmc::pf
