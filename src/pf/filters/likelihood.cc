#include "pf/filters/likelihood.h"

#include <stdexcept>

namespace hmc::pf {

double CuesLikelihoodAdapter::log_likelihood(std::span<const double> x,
                                             model::PartMask mask) const {
  if (x.size() != static_cast<std::size_t>(model::kStateDim)) {
    throw std::invalid_argument("CuesLikelihoodAdapter: the filter's state is not the 14-DOF body");
  }
  model::State s;
  for (int d = 0; d < model::kStateDim; ++d) s[d] = x[d];
  return inner_.log_likelihood(s, mask) +
         upright_.log_prior(s[model::kTorsoPitch], s[model::kTorsoRoll]);
}

Proposal Proposal::from_state(const model::State& mean, const model::State& spread) {
  Proposal p;
  for (int d = 0; d < model::kStateDim; ++d) {
    p.mean[d] = mean[d];
    p.spread[d] = spread[d];
  }
  return p;
}

}  // namespace hmc::pf
