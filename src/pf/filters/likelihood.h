// What the filters evaluate, and where re-initialisation proposals come from.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "cues/likelihood.h"
#include "model/body_model.h"
#include "model/state.h"
#include "pf/core/particle_set.h"
#include "pf/filters/upright_prior.h"

namespace hmc::pf {

/// log p(z | x) for a state of the filter's runtime dimension. Filters evaluate it through this
/// interface so that toy models of any dimension and the 14-DOF body share one code path.
/// `mask` is kTorsoHead for the first partition of the partitioned filters, kFullBody
/// otherwise; under kTorsoHead the value must depend only on the first partition's components.
/// Thread-safe and pure, like cues::Likelihood.
class StateLikelihood {
 public:
  virtual ~StateLikelihood() = default;
  virtual double log_likelihood(std::span<const double> x, model::PartMask mask) const = 0;
};

/// Adapts a cues::Likelihood (14-DOF model::State) to StateLikelihood; the state is copied into
/// a stack State per call, nothing allocates. With an UprightPrior it adds the prior on the torso
/// lean under every mask (so it cancels in the arms layer of the partitioned filters, whose
/// particles share their torso's lean).
class CuesLikelihoodAdapter final : public StateLikelihood {
 public:
  explicit CuesLikelihoodAdapter(const cues::Likelihood& inner, const UprightPrior& upright = {})
      : inner_(inner), upright_(upright) {}
  /// A single Gaussian lean prior of `upright_sd_rad` (0 = none).
  CuesLikelihoodAdapter(const cues::Likelihood& inner, double upright_sd_rad)
      : CuesLikelihoodAdapter(inner, UprightPrior{upright_sd_rad}) {}
  double log_likelihood(std::span<const double> x, model::PartMask mask) const override;

 private:
  const cues::Likelihood& inner_;
  UprightPrior upright_;
};

/// One candidate state from the detectors (face, 3D skin blobs) for (re-)initialisation: the
/// filter draws particles from N(mean, diag(spread^2)), constrained to the limits.
/// Units: those of the state space (m, rad for the body); only the first dim entries are used.
struct Proposal {
  std::array<double, kMaxDim> mean{};
  std::array<double, kMaxDim> spread{};
  /// Components the proposal sets, bit d for component d; the others keep the particle's value
  /// (all set for re-initialisation, which ignores the mask).
  std::uint32_t dims_mask = ~std::uint32_t{0};

  /// A body proposal from a State and its per-component spread.
  static Proposal from_state(const model::State& mean, const model::State& spread);
};

}  // namespace hmc::pf
