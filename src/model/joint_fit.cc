#include "model/joint_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace hmc::model {

namespace {

constexpr int kResidualJoints = 3 * kJointCount;
constexpr int kResiduals = kResidualJoints + kStateDim;
using Residual = Eigen::Matrix<double, kResiduals, 1>;
using Jacobian = Eigen::Matrix<double, kResiduals, kStateDim>;
using Normal = Eigen::Matrix<double, kStateDim, kStateDim>;

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// The segment each scored joint rides on (pose()'s joints are these segments' origins, the
// head's centre on the head frame).
constexpr std::array<Segment, kJointCount> kJointSegment{
    kHeadSeg, kUpperArmL, kUpperArmL, kForearmL, kUpperArmR, kUpperArmR, kForearmR, kTorsoSeg};

/// Joint residuals (zero for unknown targets) then the weak pull towards the start.
void residual(const BodyModel& body, const JointSet& target, const State& start, double pull,
              const State& x, Pose& scratch, Residual& r) {
  body.pose(x, scratch);
  for (int j = 0; j < kJointCount; ++j) {
    r.segment<3>(3 * j) = finite(target[j]) ? Eigen::Vector3d(scratch.joints[j] - target[j])
                                            : Eigen::Vector3d::Zero();
  }
  r.tail<kStateDim>() = pull * (x - start);
}

/// The residual's Jacobian at x, whose pose is `pose`.
void jacobian(const BodyModel& body, const JointSet& target, double pull, const State& x,
              const Pose& pose, Jacobian& jac) {
  jac.setZero();
  PointJacobian point;
  for (int j = 0; j < kJointCount; ++j) {
    if (!finite(target[j])) continue;
    body.point_jacobian(x, pose, kJointSegment[j], pose.joints[j], point);
    jac.middleRows<3>(3 * j) = point;
  }
  jac.bottomRows<kStateDim>().diagonal().setConstant(pull);
}

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

JointFit fit_state_to_joints(const BodyModel& body, const JointSet& target, const State& start_in,
                             const JointFitOptions& options) {
  const JointLimits& limits = body.limits();
  State start = start_in;
  limits.clamp(start);
  const double pull = std::sqrt(options.start_pull);
  Pose scratch;
  Residual r;
  Jacobian jac;
  State x = start;
  residual(body, target, start, pull, x, scratch, r);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    body.pose(x, scratch);
    jacobian(body, target, pull, x, scratch, jac);
    const Normal jtj = jac.transpose() * jac;
    const State g = jac.transpose() * r;
    bool improved = false;
    for (int attempt = 0; attempt < 12 && !improved; ++attempt) {
      Normal a = jtj;
      a.diagonal() += lambda * (jtj.diagonal().array() + 1e-9).matrix();
      const State dx = a.ldlt().solve(-g);
      State candidate = x + dx;
      limits.clamp(candidate);
      Residual rc;
      residual(body, target, start, pull, candidate, scratch, rc);
      const double c = rc.squaredNorm();
      if (c < cost) {
        const double gain = (cost - c) / std::max(cost, 1e-30);
        x = candidate;
        r = rc;
        cost = c;
        lambda = std::max(lambda * 0.3, 1e-9);
        improved = true;
        if (gain < options.relative_tolerance) it = options.max_iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }

  JointFit fit;
  fit.state = x;
  fit.iterations = it;
  body.pose(x, scratch);
  double sum_sq = 0.0;
  int n = 0;
  for (int j = 0; j < kJointCount; ++j) {
    if (!finite(target[j])) {
      fit.residual_m[static_cast<std::size_t>(j)] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const double d = (scratch.joints[j] - target[j]).norm();
    fit.residual_m[static_cast<std::size_t>(j)] = d;
    sum_sq += d * d;
    ++n;
  }
  fit.rms_m = n > 0 ? std::sqrt(sum_sq / n) : 0.0;
  return fit;
}

State analytic_state_from_joints(const BodyModel& body, const JointSet& t) {
  State x = body.neutral_state();
  const Eigen::Vector3d pelvis = t[kTorsoJoint];
  const Eigen::Vector3d shoulder_mid = 0.5 * (t[kShoulderL] + t[kShoulderR]);
  // B's y axis points down the spine, its x axis to the person's left (state.h).
  const Eigen::Vector3d y = (pelvis - shoulder_mid).normalized();
  Eigen::Vector3d left = t[kShoulderL] - t[kShoulderR];
  const Eigen::Vector3d xb = (left - left.dot(y) * y).normalized();
  const Eigen::Vector3d zb = xb.cross(y);
  Eigen::Matrix3d R;
  R.col(0) = xb;
  R.col(1) = y;
  R.col(2) = zb;
  // R = Ry(yaw) Rx(pitch) Rz(roll): R(1,2) = -sin(pitch), R(0,2) / R(2,2) = tan(yaw),
  // R(1,0) / R(1,1) = tan(roll).
  x[kTorsoPitch] = std::asin(std::clamp(-R(1, 2), -1.0, 1.0));
  x[kTorsoYaw] = std::atan2(R(0, 2), R(2, 2));
  x[kTorsoRoll] = std::atan2(R(1, 0), R(1, 1));
  x.head<3>() = pelvis;

  // Arms: with U = Rx(-flex) Rz(-side abd) Ry(side rot) and the bone along U's y, the upper-arm
  // direction in B is (side sin abd, cos abd cos flex, -cos abd sin flex); the forearm
  // direction in the rotated frame is Ry(side rot) (0, cos e, -sin e).
  const Eigen::Matrix3d R_B_W = R.transpose();
  const auto arm = [&](double side, int shoulder_j, int elbow_j, int wrist_j, int flex_i, int abd_i,
                       int rot_i, int elbow_i) {
    const Eigen::Vector3d d = (R_B_W * (t[elbow_j] - t[shoulder_j])).normalized();
    const double abd = std::asin(std::clamp(side * d.x(), -1.0, 1.0));
    const double flex = std::atan2(-d.z(), d.y());
    const Eigen::Matrix3d U = rot_x(-flex) * rot_z(-side * abd);
    const Eigen::Vector3d v = (U.transpose() * R_B_W * (t[wrist_j] - t[elbow_j])).normalized();
    const double e = std::acos(std::clamp(v.y(), -1.0, 1.0));
    const double phi = e > 1e-3 ? std::atan2(-v.x(), -v.z()) : 0.0;
    x[flex_i] = wrap(flex);
    x[abd_i] = abd;
    x[rot_i] = wrap(side * phi);
    x[elbow_i] = e;
  };
  arm(+1.0, kShoulderL, kElbowLJoint, kWristL, kShoulderLFlex, kShoulderLAbd, kShoulderLRot,
      kElbowL);
  arm(-1.0, kShoulderR, kElbowRJoint, kWristR, kShoulderRFlex, kShoulderRAbd, kShoulderRRot,
      kElbowR);
  body.limits().clamp(x);
  return x;
}

TruthFitter::TruthFitter(const BodyModel& body, const JointFitOptions& options)
    : body_(body), options_(options) {}

JointFit TruthFitter::fit(const JointSet& target) {
  // The analytic start uses every joint but the head.
  bool all_finite = true;
  for (int j = 0; j < kJointCount; ++j) {
    if (j != kHeadJoint) all_finite = all_finite && finite(target[j]);
  }
  JointFit best;
  best.rms_m = std::numeric_limits<double>::infinity();
  if (all_finite)
    best = fit_state_to_joints(body_, target, analytic_state_from_joints(body_, target), options_);
  if (has_previous_) {
    JointFit from_previous = fit_state_to_joints(body_, target, previous_, options_);
    if (from_previous.rms_m <= best.rms_m + 1e-6) best = from_previous;
  } else if (!all_finite) {
    best = fit_state_to_joints(body_, target, body_.neutral_state(), options_);
  }
  previous_ = best.state;
  has_previous_ = true;
  return best;
}

}  // namespace hmc::model
