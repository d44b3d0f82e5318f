// The implementation side of the filters (not part of the public API in filter.h): the state
// and scratch every filter keeps, the stream stages, and the sampling and weighting steps the
// six filters are built from (see filter.h for the algorithms). Included by filter.cc only.
//
// Thread-safety: as Filter; the helpers run tbb::parallel_for over particles internally.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "pf/filters/filter.h"
#include "pf/qmc/sobol.h"

namespace hmc::pf {

/// Stage ids of the random streams: kind in the low byte, layer/partition above it.
enum class StreamKind : std::uint32_t {
  kInit = 1,
  kResample = 2,
  kNoise = 3,
  kQmc = 4,
  kReinit = 5,
  kTrackingProposal = 6
};
constexpr std::uint32_t stream_stage(StreamKind kind, int layer) {
  return static_cast<std::uint32_t>(kind) | (static_cast<std::uint32_t>(layer) << 8);
}

/// State, scratch and the sampling/weighting steps shared by every filter; each filter is a
/// FilterBase with its own run().
class FilterBase : public Filter {
 public:
  /// Throws config::ConfigError (bad config) or std::invalid_argument (bad space).
  FilterBase(const FilterConfig& config, const StateSpace& space, int layers);
  FilterBase(const FilterBase&) = delete;
  FilterBase& operator=(const FilterBase&) = delete;

  const FilterConfig& config() const override { return config_; }
  const StateSpace& space() const override { return space_; }
  int particles() const override { return n_; }
  int layers() const override { return layers_; }
  std::int64_t total_evaluations() const override { return total_evaluations_; }
  std::span<const double> estimate_weights() const override { return estimate_weights_; }

 protected:
  /// The filter's sampling and weighting for one frame.
  virtual void run(ParticleSet& set, const StateLikelihood& likelihood,
                   const StepContext& context) = 0;
  virtual bool uses_qmc() const { return false; }

  /// Evaluates every particle under `mask` into `out` (parallel), counting the evaluations.
  void evaluate(const ParticleSet& set, const StateLikelihood& likelihood, model::PartMask mask,
                std::span<double> out);
  /// Resamples by the set's weights with the configured scheme, stage (kResample, layer).
  void resample(ParticleSet& set, std::uint64_t frame, int layer);
  /// Random-walk noise on [begin, end) for every particle, pseudo-random normals keyed by
  /// (particle, stage (kNoise, layer)), noise scaled by `scale`.
  void diffuse(ParticleSet& set, std::uint64_t frame, int layer, int begin, int end, double scale);
  /// Guo & Wang QMC sampling over the whole population on [begin, end): a scrambled Sobol set in
  /// 1 + (end - begin) dimensions keyed by stage (kQmc, layer), first coordinate picks parents.
  void qmc_resample_diffuse(ParticleSet& set, std::uint64_t frame, int layer, int begin, int end);
  /// Table I steps 5-8 on [begin, end).
  void table1_resample_diffuse(ParticleSet& set, std::uint64_t frame, int layer, int begin,
                               int end);
  /// Two-partition weighting; see the file comment.
  void run_partitioned(ParticleSet& set, const StateLikelihood& likelihood,
                       const StepContext& context, bool qmc_population, bool table1);

  FilterConfig config_;
  StateSpace space_;
  int layers_;
  int n_;
  std::int64_t total_evaluations_ = 0;
  Sobol sobol_;
  // Scratch, sized once.
  std::vector<int> ancestors_;
  std::vector<int> counts_;
  std::vector<int> ranks_;
  std::vector<double> cumulative_;
  std::vector<double> log_w_;
  std::vector<double> estimate_weights_;

 private:
  void do_initialize(ParticleSet& set, const Proposal& prior, std::uint64_t frame) override;
  Estimate do_step(ParticleSet& set, const StateLikelihood& likelihood,
                   const StepContext& context) override;
  int reinitialise(ParticleSet& set, const StepContext& context);
  int propose_while_tracking(ParticleSet& set, const StepContext& context);
  /// Particles a share of the population makes (0 for a share <= 0), count.
  int share_of_particles(double share) const;
  /// Redraws k evenly spaced particles from `candidates`, round-robin, on streams keyed by
  /// (frame, particle, kind); with `masked` only each candidate's dims_mask components.
  void draw_from(ParticleSet& set, std::span<const Proposal> candidates, int k, int offset,
                 StreamKind kind, bool masked, std::uint64_t frame) const;
};

}  // namespace hmc::pf
