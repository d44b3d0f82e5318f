// The filter output: mean estimate, spread, effective sample size, likelihood summary (the
// track monitor's lock test, pf/core/lock_test.h, judges the status from it).
// The filters take the mean under mode_weights (the likeliest mode's particles) flattened by
// temper_weights, and the rest under the set's weights.
//
// Mean: weighted arithmetic mean for linear components, weighted circular mean
// atan2(sum w sin, sum w cos) for angles. Spread: weighted standard deviation for linear
// components, circular standard deviation sqrt(-2 ln R) for angles (R the mean resultant
// length), in state units. joint_estimate() gives the same for the scored 3D joints of the body.
// All sums run serially in particle order, so results do not depend on the thread count.
// Thread-safety: reentrant functions on caller-owned data.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "model/body_model.h"
#include "model/state.h"
#include "pf/core/particle_set.h"
#include "pf/core/state_space.h"
#include "pf/core/track_status.h"

namespace hmc::pf {

struct Estimate {
  int dim = 0;
  /// Mean per component under the mean weights (compute_estimate), state units.
  std::array<double, kMaxDim> mean{};
  /// Spread per component, state units.
  std::array<double, kMaxDim> spread{};
  /// RMS of the spread over the linear components (metres for the body), the lock test uses it.
  double position_spread = 0.0;
  /// Effective sample size of the final weights, particles.
  double ess = 0.0;
  /// Weighted mean and maximum of the final full-model log-likelihoods.
  double mean_log_likelihood = 0.0;
  double max_log_likelihood = 0.0;
  /// Likelihood evaluations spent in this step.
  std::int64_t evaluations = 0;
  /// Particles per layer and likelihood layers per frame of the filter that produced it.
  int particles = 0;
  int layers = 0;
  /// Particles drawn from the detection proposals in this step, count.
  int reinitialised = 0;
  /// Particles given partial components from the tracking proposals in this step, count.
  int proposed = 0;

  /// The mean as a body state; throws std::logic_error unless dim == 14.
  model::State state() const;
};

/// Mean, spread, position spread, ESS and log-likelihood summary of a weighted set.
void compute_estimate(const ParticleSet& set, const StateSpace& space, Estimate& out);
/// The same with the mean taken under `mean_weights` (normalised, one per particle, e.g. from
/// mode_weights); the spread, ESS and log-likelihood summary stay those of the set's weights.
void compute_estimate(const ParticleSet& set, std::span<const double> mean_weights,
                      const StateSpace& space, Estimate& out);

/// The set's weights restricted to its most likely mode, normalised, into `out` (size()
/// entries): a flat-kernel mean shift over the first `position_dims` components (state units,
/// metres for the body's torso position) starts at the particle of highest finite
/// log-likelihood and moves to the weighted mean of the particles within `radius` until it
/// stays put; the particles in that last ball keep their weights, the rest get 0. A set split
/// between a person and a skin-coloured chair, or a body hanging from a hand, reports the
/// likelier one instead of a pose between them. radius <= 0, or no finite log-likelihood or
/// weight in the ball, copies the weights. Serial, no allocation.
void mode_weights(const ParticleSet& set, int position_dims, double radius, std::span<double> out);

/// Raises each weight in `w` to `power` (>= 0) and renormalises, in place; zero weights stay
/// zero, power 1 leaves `w` as it is and power 0 gives every particle of non-zero weight the
/// same share. All zero stays all zero. Serial, no allocation.
void temper_weights(std::span<double> w, double power);

/// Weighted mean position of each scored joint and its spread (weighted RMS distance to that
/// mean), metres in W. Runs forward kinematics for every particle (serially, no allocation).
void joint_estimate(const ParticleSet& set, const model::BodyModel& body,
                    std::array<Eigen::Vector3d, model::kJointCount>& mean,
                    std::array<double, model::kJointCount>& spread);
/// The same under `weights` (normalised, one per particle, e.g. Filter::estimate_weights()).
void joint_estimate(const ParticleSet& set, std::span<const double> weights,
                    const model::BodyModel& body,
                    std::array<Eigen::Vector3d, model::kJointCount>& mean,
                    std::array<double, model::kJointCount>& spread);

}  // namespace hmc::pf
