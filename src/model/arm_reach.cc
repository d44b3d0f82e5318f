#include "model/arm_reach.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>

namespace hmc::model {
namespace {

// Damped Gauss-Newton from x's arm; returns the final distance. The torso stays where x has
// it, so its frame is computed once and only the arm's chain per evaluation.
double solve(const BodyModel& model, Arm arm, const Eigen::Vector3d& target_W,
             const ArmReachConfig& config, State& x) {
  const std::array<int, 4> idx = arm_indices(arm);
  const JointLimits& limits = model.limits();
  constexpr double kStepRad = 1e-5;
  const Eigen::Isometry3d T_W_B = model.torso_frame(x);
  Eigen::Vector3d error = target_W - model.hand_centre(T_W_B, x, arm);
  for (int it = 0; it < config.iterations && error.norm() > 1e-4; ++it) {
    Eigen::Matrix<double, 3, 4> J;
    for (int c = 0; c < 4; ++c) {
      State xp = x;
      xp[idx[c]] += kStepRad;
      J.col(c) = (model.hand_centre(T_W_B, xp, arm) - (target_W - error)) / kStepRad;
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
    error = target_W - model.hand_centre(T_W_B, x, arm);
  }
  return error.norm();
}

}  // namespace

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

ArmPair reach_arm_pair(const BodyModel& model, std::span<const Eigen::Vector3d> candidates,
                       double max_miss_m, State& x, const ArmReachConfig& config) {
  const int n = std::min(static_cast<int>(candidates.size()), kMaxArmPairCandidates);
  std::array<State, kMaxArmPairCandidates> reached_l;
  std::array<State, kMaxArmPairCandidates> reached_r;
  std::array<double, kMaxArmPairCandidates> miss_l{};
  std::array<double, kMaxArmPairCandidates> miss_r{};
  for (int i = 0; i < n; ++i) {
    reached_l[i] = x;
    miss_l[i] = reach(model, Arm::kLeft, candidates[i], reached_l[i], config);
    reached_r[i] = x;
    miss_r[i] = reach(model, Arm::kRight, candidates[i], reached_r[i], config);
  }
  // An arm without a candidate costs the largest miss allowed, so one reaching arm beats none.
  const auto cost = [max_miss_m](const std::array<double, kMaxArmPairCandidates>& miss, int i) {
    return i < 0 ? max_miss_m : miss[i];
  };
  ArmPair best;
  double best_cost = 2.0 * max_miss_m;
  for (int l = -1; l < n; ++l) {
    if (l >= 0 && miss_l[l] > max_miss_m) continue;
    for (int r = -1; r < n; ++r) {
      if (r >= 0 && (miss_r[r] > max_miss_m || r == l)) continue;
      const double total = cost(miss_l, l) + cost(miss_r, r);
      if (total < best_cost) {
        best_cost = total;
        best = {l, r};
      }
    }
  }
  if (best.left >= 0) {
    for (const int d : arm_indices(Arm::kLeft)) x[d] = reached_l[best.left][d];
  }
  if (best.right >= 0) {
    for (const int d : arm_indices(Arm::kRight)) x[d] = reached_r[best.right][d];
  }
  return best;
}

}  // namespace hmc::model
