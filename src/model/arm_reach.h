// Inverse kinematics of one arm: the shoulder and elbow angles that put the hand centre on a
// point in W (a detected skin blob), for proposals that pull a lost arm back onto a hand.
// Units: metres in W, radians. Thread-safety: free functions, no state.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>

#include "model/body_model.h"
#include "model/state.h"

namespace hmc::model {

/// Settings of reach(); the defaults converge to millimetres on reachable targets.
struct ArmReachConfig {
  /// Gauss-Newton iterations per start, count.
  int iterations = 12;
  /// Damping of the least-squares step, m (keeps the step small near a straight elbow).
  double damping_m = 0.03;
  /// Largest hand displacement one step aims for, m.
  double max_step_m = 0.15;
};

/// Sets the four angles of `arm` in `x` (shoulder flexion, abduction, rotation, elbow) so that
/// the hand centre comes as close to `target_W` as the joint limits allow, starting from x's own
/// arm and, unless that reaches, from a half-raised arm, and keeping the better; the torso and the
/// other arm are left as they are. Returns the remaining hand-to-target distance, m. Allocates
/// nothing.
double reach(const BodyModel& model, Arm arm, const Eigen::Vector3d& target_W, State& x,
             const ArmReachConfig& config = {});

/// Which arms reach_arm_pair() set.
struct ArmPair {
  int left = -1;   ///< index of the candidate the left hand reaches, or -1 (arm unchanged)
  int right = -1;  ///< the same for the right hand
  bool both() const { return left >= 0 && right >= 0; }
};

/// The most candidates reach_arm_pair() considers.
inline constexpr int kMaxArmPairCandidates = 32;

/// Sets both arms of `x` onto the pair of distinct `candidates` (hand centres in W, m) that
/// they reach best, each arm within `max_miss_m` (reach()); an arm that reaches none keeps its
/// angles, and the torso is left as it is. Considers the first kMaxArmPairCandidates
/// candidates. Allocates nothing.
ArmPair reach_arm_pair(const BodyModel& model, std::span<const Eigen::Vector3d> candidates,
                       double max_miss_m, State& x, const ArmReachConfig& config = {});

}  // namespace hmc::model
