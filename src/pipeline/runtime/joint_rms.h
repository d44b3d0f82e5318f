// RMS joint error against ground truth, scored like the paper and DESIGN.md: per joint, the
// Euclidean error RMS over frames (and the RMS of each of its X, Y, Z components); the overall
// figures average those per-joint values over the scored joints.
// Units: metres in W. Joints in model::kJointNames order.
// Thread-safety: thread-compatible.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "model/body_model.h"

namespace hmc::pipeline {

struct JointError {
  double rms_m = 0.0;                  ///< RMS of the Euclidean error, m
  std::array<double, 3> axis_rms_m{};  ///< RMS of the X, Y, Z error components, m
  int64_t frames = 0;                  ///< frames that scored this joint
};

struct RmsReport {
  std::array<JointError, model::kJointCount> joints{};
  double mean_rms_m = 0.0;                  ///< mean over joints of rms_m, m
  std::array<double, 3> mean_axis_rms_m{};  ///< mean over joints of axis_rms_m, m
  int64_t frames = 0;                       ///< frames with truth that were scored
};

class JointRmsAccumulator {
 public:
  using Joints = std::array<Eigen::Vector3d, model::kJointCount>;

  /// Adds one frame. A truth joint with a non-finite coordinate is skipped (unknown there).
  void add(const Joints& estimate_W, const Joints& truth_W);
  /// Per-joint and mean figures; joints never scored report 0 and are left out of the means.
  RmsReport report() const;
  int64_t frames() const { return frames_; }

 private:
  std::array<std::array<double, 3>, model::kJointCount> sum_sq_{};
  std::array<int64_t, model::kJointCount> count_{};
  int64_t frames_ = 0;
};

}  // namespace hmc::pipeline
