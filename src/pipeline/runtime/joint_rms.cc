#include "pipeline/runtime/joint_rms.h"

#include <cmath>

namespace hmc::pipeline {

void JointRmsAccumulator::add(const Joints& estimate_W, const Joints& truth_W) {
  for (int j = 0; j < model::kJointCount; ++j) {
    if (!truth_W[j].allFinite()) continue;
    const Eigen::Vector3d e = estimate_W[j] - truth_W[j];
    for (int a = 0; a < 3; ++a) sum_sq_[j][a] += e[a] * e[a];
    ++count_[j];
  }
  ++frames_;
}

RmsReport JointRmsAccumulator::report() const {
  RmsReport r;
  r.frames = frames_;
  int scored = 0;
  for (int j = 0; j < model::kJointCount; ++j) {
    JointError& out = r.joints[j];
    out.frames = count_[j];
    if (count_[j] == 0) continue;
    const double n = static_cast<double>(count_[j]);
    double total = 0.0;
    for (int a = 0; a < 3; ++a) {
      out.axis_rms_m[a] = std::sqrt(sum_sq_[j][a] / n);
      total += sum_sq_[j][a];
    }
    out.rms_m = std::sqrt(total / n);
    r.mean_rms_m += out.rms_m;
    for (int a = 0; a < 3; ++a) r.mean_axis_rms_m[a] += out.axis_rms_m[a];
    ++scored;
  }
  if (scored > 0) {
    r.mean_rms_m /= scored;
    for (double& v : r.mean_axis_rms_m) v /= scored;
  }
  return r;
}

}  // namespace hmc::pipeline
