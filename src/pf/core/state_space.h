// The space the filters work in: dimension, per-component random-walk sigma, limits, which
// components are angles, and where the second partition starts.
//
// The filters take the dimension at run time so the same code runs the 14-DOF body (the main
// instance, StateSpace::body) and low-dimensional toy models in tests (StateSpace::toy). The
// partitioned filters use two partitions, [0, partition_split) scored with PartMask::kTorsoHead
// and [partition_split, dim) scored with PartMask::kFullBody; for the body the split is 6 (torso
// 6 DOF, then arms 8 DOF).
//
// Units: those of the state (metres, radians for the body). Thread-safety: a plain value.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>

#include "model/state.h"
#include "pf/core/particle_set.h"

namespace hmc::pf {

struct StateSpace {
  int dim = 0;
  /// Random-walk standard deviation per component, per frame (state units).
  std::array<double, kMaxDim> sigma{};
  /// Inclusive limits per component; components are clamped into them (JointLimits::clamp
  /// semantics). +-infinity means unbounded.
  std::array<double, kMaxDim> lower{};
  std::array<double, kMaxDim> upper{};
  /// True for angles: circular mean and spread; unbounded angles wrap into (-pi, pi].
  std::array<bool, kMaxDim> angle{};
  /// First component of the second partition (1..dim-1).
  int partition_split = 1;

  /// The 14-DOF body: sigmas per component, limits from `limits`, angles per model::is_angle.
  static StateSpace body(std::span<const double> sigma, const model::JointLimits& limits,
                         int partition_split = model::kArmsPartitionBegin);
  /// A toy space of `dim` linear, unbounded components with the same sigma.
  static StateSpace toy(int dim, double sigma, int partition_split);

  /// Throws std::invalid_argument naming the field.
  void validate() const;

  /// Clamps (bounded) or wraps (unbounded angle) component d.
  double constrain(int d, double v) const;
};

/// Adds sigma[d] * scale * normals[d - begin] to components [begin, end) of particle i and
/// constrains them. Safe to call for distinct i from different threads.
void random_walk(ParticleSet& set, int i, const StateSpace& space, int begin, int end,
                 const double* normals, double scale);

}  // namespace hmc::pf
