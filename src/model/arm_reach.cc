#include "model/arm_reach.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>

namespace hmc::model {
namespace {

const Eigen::Vector3d& hand_of(const Pose& pose, Arm arm) {
  return arm == Arm::kLeft ? pose.hand_centre_l : pose.hand_centre_r;
}

// Damped Gauss-Newton from x's arm; returns the final distance.
double solve(const BodyModel& model, Arm arm, const Eigen::Vector3d& target_W,
             const ArmReachConfig& config, State& x) {
  const std::array<int, 4> idx = arm_indices(arm);
  const JointLimits& limits = model.limits();
  constexpr double kStepRad = 1e-5;
  Pose pose;
  model.pose(x, pose);
  Eigen::Vector3d error = target_W - hand_of(pose, arm);
  for (int it = 0; it < config.iterations && error.norm() > 1e-4; ++it) {
    Eigen::Matrix<double, 3, 4> J;
    for (int c = 0; c < 4; ++c) {
      State xp = x;
      xp[idx[c]] += kStepRad;
      model.pose(xp, pose);
      J.col(c) = (hand_of(pose, arm) - (target_W - error)) / kStepRad;
    }
    const Eigen::Matrix3d JJt =
        J * J.transpose() + config.damping_m * config.damping_m * Eigen::Matrix3d::Identity();
    // Clamping the error keeps a far target from throwing the linearisation away.
    const double norm = error.norm();
    const Eigen::Vector3d goal =
        norm > config.max_step_m ? error * (config.max_step_m / norm) : error;
    const Eigen::Vector4d step = J.transpose() * JJt.ldlt().solve(goal);
    for (int c = 0; c < 4; ++c) {
      const int d = idx[c];
      x[d] = std::clamp(x[d] + step[c], limits.min[d], limits.max[d]);
    }
    model.pose(x, pose);
    error = target_W - hand_of(pose, arm);
  }
  return error.norm();
}

}  // namespace

std::array<int, 4> arm_indices(Arm arm) {
  if (arm == Arm::kLeft) return {kShoulderLFlex, kShoulderLAbd, kShoulderLRot, kElbowL};
  return {kShoulderRFlex, kShoulderRAbd, kShoulderRRot, kElbowR};
}

double reach(const BodyModel& model, Arm arm, const Eigen::Vector3d& target_W, State& x,
             const ArmReachConfig& config) {
  State from_own = x;
  const double own = solve(model, arm, target_W, config, from_own);
  if (own < 0.01) {
    x = from_own;
    return own;
  }
  // From an arm folded the wrong way the local solution can stay on the wrong side of the body,
  // so also start from fixed postures (half raised forwards and sideways; across the body;
  // raised overhead), stopping at the first that reaches.
  static constexpr std::array<std::array<double, 4>, 3> kStarts{
      {{0.8, 0.8, 0.0, 0.5}, {1.2, -0.2, 0.8, 1.2}, {2.5, 0.3, 0.0, 0.3}}};
  const std::array<int, 4> idx = arm_indices(arm);
  double best = own;
  x = from_own;
  for (const auto& start : kStarts) {
    State candidate = from_own;
    for (int c = 0; c < 4; ++c) candidate[idx[c]] = start[c];
    const double miss = solve(model, arm, target_W, config, candidate);
    // Prefer the solution nearer the current arm unless another reaches clearly closer.
    if (miss + 0.01 < best) {
      best = miss;
      x = candidate;
    }
    if (best < 0.01) break;
  }
  return best;
}

}  // namespace hmc::model
