// Inverse kinematics of the body model: the state whose joints best match given 3D joints
// (least squares through the forward kinematics, within the joint limits), a closed-form start
// for it, and a fitter that follows a sequence of joint sets frame to frame. The oracle
// (pipeline/eval/oracle.h) fits it to ground truth to find the model's error floor.
// Units: metres and radians, joints in W. Thread-safety: the functions are reentrant;
// TruthFitter is thread-compatible (it keeps the previous frame's fit).
#pragma once

#include <Eigen/Core>
#include <array>

#include "model/body_model.h"
#include "model/state.h"

namespace hmc::model {

/// One 3D point per joint, model::kJointNames order, W, m (non-finite: unknown).
using JointSet = std::array<Eigen::Vector3d, kJointCount>;

struct JointFitOptions {
  int max_iterations = 60;
  /// Stop when a step lowers the cost by less than this fraction.
  double relative_tolerance = 1e-10;
  /// Weak pull towards the start state per unit of residual weight, unitless. Keeps the
  /// components the joints do not determine (shoulder rotation of a straight arm) where the
  /// previous frame left them instead of drifting.
  double start_pull = 1e-4;
};

struct JointFit {
  State state = State::Zero();
  /// Per joint distance between the fitted model's joint and the target (NaN: no target), m.
  std::array<double, kJointCount> residual_m{};
  /// RMS over the targets of the residual, m.
  double rms_m = 0.0;
  int iterations = 0;
};

/// Least-squares fit of the state to `target` joints (non-finite targets ignored), by projected
/// Levenberg-Marquardt (the forward kinematics' Jacobian in closed form,
/// BodyModel::point_jacobian) from `start` clamped to the limits.
JointFit fit_state_to_joints(const BodyModel& body, const JointSet& target, const State& start,
                             const JointFitOptions& options = {});

/// A closed-form state whose torso frame and arm directions match `target` (pelvis at the torso
/// joint, torso axes from the shoulders, arm angles from the elbow and wrist directions),
/// clamped to the limits: the start of the first frame's fit. Needs every target joint but the
/// head finite.
State analytic_state_from_joints(const BodyModel& body, const JointSet& target);

/// Fits every frame, starting from the previous frame's fit, and also from the analytic state,
/// keeping the better of the two.
class TruthFitter {
 public:
  explicit TruthFitter(const BodyModel& body, const JointFitOptions& options = {});
  JointFit fit(const JointSet& target);
  void reset() { has_previous_ = false; }

 private:
  const BodyModel& body_;
  JointFitOptions options_;
  State previous_ = State::Zero();
  bool has_previous_ = false;
};

}  // namespace hmc::model
