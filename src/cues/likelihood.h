// The interface the particle filters evaluate: log p(z_k | x) for one state hypothesis
// against the current frame's measurements.
#pragma once

#include "model/body_model.h"
#include "model/state.h"

namespace hmc::cues {

class Likelihood {
 public:
  virtual ~Likelihood() = default;
  /// log p(z | x) up to an additive constant, for the parts in `mask` (kTorsoHead for the
  /// first partition of the partitioned filters). Pure with respect to `x`: the same x gives
  /// the same value whatever thread calls it. Thread-safe: called concurrently from TBB worker
  /// threads; implementations keep per-thread scratch (on the calling thread's stack, as
  /// cues::CueLikelihood does, or indexed by tbb::this_task_arena::current_thread_index()) and
  /// allocate nothing per call.
  virtual double log_likelihood(const model::State& x, model::PartMask mask) const = 0;
};

}  // namespace hmc::cues
