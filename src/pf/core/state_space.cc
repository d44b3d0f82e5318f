#include "pf/core/state_space.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hmc::pf {

StateSpace StateSpace::body(std::span<const double> sigma, const model::JointLimits& limits,
                            int partition_split) {
  if (sigma.size() != static_cast<std::size_t>(model::kStateDim)) {
    throw std::invalid_argument("StateSpace::body: need " + std::to_string(model::kStateDim) +
                                " sigmas, got " + std::to_string(sigma.size()));
  }
  StateSpace s;
  s.dim = model::kStateDim;
  for (int d = 0; d < model::kStateDim; ++d) {
    s.sigma[d] = sigma[d];
    s.lower[d] = limits.min[d];
    s.upper[d] = limits.max[d];
    s.angle[d] = model::is_angle(d);
  }
  s.partition_split = partition_split;
  s.validate();
  return s;
}

StateSpace StateSpace::toy(int dim, double sigma, int partition_split) {
  StateSpace s;
  s.dim = dim;
  for (int d = 0; d < kMaxDim; ++d) {
    s.sigma[d] = sigma;
    s.lower[d] = -std::numeric_limits<double>::infinity();
    s.upper[d] = std::numeric_limits<double>::infinity();
  }
  s.partition_split = partition_split;
  s.validate();
  return s;
}

void StateSpace::validate() const {
  if (dim < 2 || dim > kMaxDim) {
    throw std::invalid_argument("StateSpace.dim: " + std::to_string(dim) + " is outside 2.." +
                                std::to_string(kMaxDim));
  }
  if (partition_split < 1 || partition_split >= dim) {
    throw std::invalid_argument("StateSpace.partition_split: " + std::to_string(partition_split) +
                                " must be in 1.." + std::to_string(dim - 1));
  }
  for (int d = 0; d < dim; ++d) {
    if (!(sigma[d] >= 0.0) || !std::isfinite(sigma[d])) {
      throw std::invalid_argument("StateSpace.sigma[" + std::to_string(d) +
                                  "] must be finite and >= 0");
    }
    if (!(lower[d] <= upper[d])) {
      throw std::invalid_argument("StateSpace.lower[" + std::to_string(d) +
                                  "] must not exceed upper");
    }
  }
}

double StateSpace::constrain(int d, double v) const {
  if (angle[d] && !std::isfinite(lower[d]) && !std::isfinite(upper[d])) {
    v = std::remainder(v, 2.0 * M_PI);
    return v;
  }
  return std::clamp(v, lower[d], upper[d]);
}

void random_walk(ParticleSet& set, int i, const StateSpace& space, int begin, int end,
                 const double* normals, double scale) {
  for (int d = begin; d < end; ++d) {
    set.x(d, i) = space.constrain(d, set.x(d, i) + space.sigma[d] * scale * normals[d - begin]);
  }
}

}  // namespace hmc::pf
