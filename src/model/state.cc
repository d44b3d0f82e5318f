#include "model/state.h"

#include <algorithm>
#include <string>

namespace hmc::model {

void JointLimits::clamp(State& x) const {
  for (int i = 0; i < kStateDim; ++i) x[i] = std::clamp(x[i], min[i], max[i]);
}

bool JointLimits::contains(const State& x) const {
  for (int i = 0; i < kStateDim; ++i) {
    if (x[i] < min[i] || x[i] > max[i]) return false;
  }
  return true;
}

void JointLimits::validate() const {
  for (int i = 0; i < kStateDim; ++i) {
    if (!(min[i] <= max[i])) {
      throw config::ConfigError("limits: min[" + std::to_string(i) + "] (" +
                                std::string(kStateNames[i]) + ") must not exceed max[" +
                                std::to_string(i) + "]");
    }
  }
}

}  // namespace hmc::model
