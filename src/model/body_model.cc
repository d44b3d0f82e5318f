#include "model/body_model.h"

#include <cmath>
#include <string>

namespace hmc::model {

Eigen::Matrix3d rot_x(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d rot_y(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
}
Eigen::Matrix3d rot_z(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

void BodyShape::validate() const {
  if (pelvis_to_shoulder >= pelvis_to_neck) {
    throw config::ConfigError(
        "shape.pelvis_to_shoulder must be below shape.pelvis_to_neck (shoulders sit under the "
        "neck base)");
  }
  if (neck_to_head_centre <= head_half_height * 0.5) {
    throw config::ConfigError(
        "shape.neck_to_head_centre must exceed half of shape.head_half_height");
  }
}

BodyModel::BodyModel(const BodyModelConfig& config) : config_(config) {
  const BodyShape& s = config_.shape;
  // Torso runs up from the pelvis: -y in B.
  cones_[kTorsoSeg] = {0.0, -s.pelvis_to_neck, s.torso_bottom_half_width, s.torso_top_half_width,
                       s.torso_depth_ratio};
  // Head frame at the neck base; a slightly tapered cone from chin to crown.
  cones_[kHeadSeg] = {-(s.neck_to_head_centre - s.head_half_height),
                      -(s.neck_to_head_centre + s.head_half_height), 0.85 * s.head_half_width,
                      0.95 * s.head_half_width, s.head_half_depth / s.head_half_width};
  const Cone upper{0.0, s.upper_arm_length, s.shoulder_radius, s.elbow_radius, 1.0};
  const Cone fore{0.0, s.forearm_length, s.elbow_radius, s.wrist_radius, 1.0};
  const Cone hand{0.0, s.hand_length, s.wrist_radius, s.fingertip_radius, 1.0};
  cones_[kUpperArmL] = cones_[kUpperArmR] = upper;
  cones_[kForearmL] = cones_[kForearmR] = fore;
  cones_[kHandL] = cones_[kHandR] = hand;
}

Eigen::Isometry3d BodyModel::torso_frame(const State& x) const {
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
  T_W_B.linear() = rot_y(x[kTorsoYaw]) * rot_x(x[kTorsoPitch]) * rot_z(x[kTorsoRoll]);
  T_W_B.translation() = x.head<3>();
  return T_W_B;
}

void BodyModel::arm_frames(const Eigen::Isometry3d& T_W_B, const State& x, Arm arm,
                           Eigen::Isometry3d& T_W_upper, Eigen::Isometry3d& T_W_fore,
                           Eigen::Isometry3d& T_W_hand) const {
  const BodyShape& s = config_.shape;
  const bool left = arm == Arm::kLeft;
  // side = +1 for the left arm (at +x in B), -1 for the right; mirroring keeps positive
  // abduction outwards and positive rotation internal on both sides.
  const double side = left ? 1.0 : -1.0;
  const auto [flex_i, abd_i, rot_i, elbow_i] = arm_indices(arm);
  Eigen::Isometry3d T_B_U = Eigen::Isometry3d::Identity();
  T_B_U.translation() = Eigen::Vector3d(side * s.shoulder_half_width, -s.pelvis_to_shoulder, 0.0);
  T_B_U.linear() = rot_x(-x[flex_i]) * rot_z(-side * x[abd_i]) * rot_y(side * x[rot_i]);
  Eigen::Isometry3d T_U_F = Eigen::Isometry3d::Identity();
  T_U_F.translation() = Eigen::Vector3d(0.0, s.upper_arm_length, 0.0);
  T_U_F.linear() = rot_x(-x[elbow_i]);
  Eigen::Isometry3d T_F_H = Eigen::Isometry3d::Identity();
  T_F_H.translation() = Eigen::Vector3d(0.0, s.forearm_length, 0.0);
  T_W_upper = T_W_B * T_B_U;
  T_W_fore = T_W_upper * T_U_F;
  T_W_hand = T_W_fore * T_F_H;
}

Eigen::Vector3d BodyModel::hand_centre(const Eigen::Isometry3d& T_W_B, const State& x,
                                       Arm arm) const {
  const BodyShape& s = config_.shape;
  Eigen::Isometry3d T_W_upper, T_W_fore, T_W_hand;
  arm_frames(T_W_B, x, arm, T_W_upper, T_W_fore, T_W_hand);
  return T_W_hand * Eigen::Vector3d(0.0, s.palm_centre_fraction * s.hand_length, 0.0);
}

namespace {

// A joint's rotation axis in W (unit) and a point on it, m.
struct JointAxis {
  Eigen::Vector3d axis;
  Eigen::Vector3d origin;
};

// The four joint axes of an arm, in arm_indices order (flexion, abduction, rotation, elbow),
// from the torso rotation, the upper-arm frame and the flexion. R_B_U = Rx(-flex)
// Rz(-side abd) Ry(side rot) and the elbow is Rx(-elbow) in U, so the flexion turns about -x
// of B, the abduction about -side z of B Rx(-flex), the rotation about side y of U and the
// elbow about -x of U.
std::array<JointAxis, 4> arm_axes(const Eigen::Matrix3d& R_W_B, const Eigen::Isometry3d& T_W_upper,
                                  const Eigen::Vector3d& elbow_W, double flex, double side) {
  const Eigen::Matrix3d& R_W_U = T_W_upper.linear();
  const Eigen::Vector3d& shoulder_W = T_W_upper.translation();
  return {{{-R_W_B.col(0), shoulder_W},
           {-side * (R_W_B * Eigen::Vector3d(0.0, std::sin(flex), std::cos(flex))), shoulder_W},
           {side * R_W_U.col(1), shoulder_W},
           {-R_W_U.col(0), elbow_W}}};
}

}  // namespace

void BodyModel::point_jacobian(const State& x, const Pose& pose, Segment segment,
                               const Eigen::Vector3d& p_W, PointJacobian& J) const {
  J.setZero();
  J.leftCols<3>().setIdentity();
  // R_W_B = Ry(yaw) Rx(pitch) Rz(roll): yaw turns about W's y, pitch about Ry(yaw) x, roll
  // about B's z; all three through the pelvis.
  const Eigen::Isometry3d& T_W_B = pose.T_W_S[kTorsoSeg];
  const Eigen::Vector3d arm_W = p_W - T_W_B.translation();
  const double yaw = x[kTorsoYaw];
  J.col(kTorsoYaw) = Eigen::Vector3d::UnitY().cross(arm_W);
  J.col(kTorsoPitch) = Eigen::Vector3d(std::cos(yaw), 0.0, -std::sin(yaw)).cross(arm_W);
  J.col(kTorsoRoll) = T_W_B.linear().col(2).cross(arm_W);
  if (segment == kTorsoSeg || segment == kHeadSeg) return;

  const bool left = segment == kUpperArmL || segment == kForearmL || segment == kHandL;
  const int upper = left ? kUpperArmL : kUpperArmR;
  const std::array<int, 4> columns = arm_indices(left ? Arm::kLeft : Arm::kRight);
  const auto axes = arm_axes(T_W_B.linear(), pose.T_W_S[upper], pose.T_W_S[upper + 1].translation(),
                             x[columns[0]], left ? 1.0 : -1.0);
  // The elbow moves only the forearm and the hand.
  const int turning = segment == upper ? 3 : 4;
  for (int c = 0; c < turning; ++c) {
    J.col(columns[c]) = axes[c].axis.cross(p_W - axes[c].origin);
  }
}

void BodyModel::pose(const State& x, Pose& out) const {
  const BodyShape& s = config_.shape;
  const Eigen::Isometry3d T_W_B = torso_frame(x);
  out.T_W_S[kTorsoSeg] = T_W_B;

  Eigen::Isometry3d T_B_head = Eigen::Isometry3d::Identity();
  T_B_head.translation() = Eigen::Vector3d(0.0, -s.pelvis_to_neck, 0.0);
  out.T_W_S[kHeadSeg] = T_W_B * T_B_head;
  arm_frames(T_W_B, x, Arm::kLeft, out.T_W_S[kUpperArmL], out.T_W_S[kForearmL], out.T_W_S[kHandL]);
  arm_frames(T_W_B, x, Arm::kRight, out.T_W_S[kUpperArmR], out.T_W_S[kForearmR], out.T_W_S[kHandR]);

  const Eigen::Vector3d palm(0.0, s.palm_centre_fraction * s.hand_length, 0.0);
  out.joints[kHeadJoint] = out.T_W_S[kHeadSeg] * Eigen::Vector3d(0.0, -s.neck_to_head_centre, 0.0);
  // The head frame's +y points down the neck and its -z is the face's forward direction.
  out.face_skin =
      out.T_W_S[kHeadSeg] *
      Eigen::Vector3d(0.0, s.face_skin_down - s.neck_to_head_centre, -s.face_skin_forward);
  out.joints[kShoulderL] = out.T_W_S[kUpperArmL].translation();
  out.joints[kElbowLJoint] = out.T_W_S[kForearmL].translation();
  out.joints[kWristL] = out.T_W_S[kHandL].translation();
  out.joints[kShoulderR] = out.T_W_S[kUpperArmR].translation();
  out.joints[kElbowRJoint] = out.T_W_S[kForearmR].translation();
  out.joints[kWristR] = out.T_W_S[kHandR].translation();
  out.joints[kTorsoJoint] = T_W_B.translation();
  out.hand_centre_l = out.T_W_S[kHandL] * palm;
  out.hand_centre_r = out.T_W_S[kHandR] * palm;
}

namespace {

// `changed` with the pelvis moved so that its head centre sits where `original`'s does.
State keep_head(const BodyModel& body, const State& original, State changed) {
  Pose pose;
  body.pose(original, pose);
  const Eigen::Vector3d head_W = pose.joints[kHeadJoint];
  body.pose(changed, pose);
  changed.head<3>() += head_W - pose.joints[kHeadJoint];
  return changed;
}

}  // namespace

State BodyModel::lean_keeping_head(const State& x, double lean_rad) const {
  State out = x;
  out[kTorsoPitch] += lean_rad;
  return keep_head(*this, x, out);
}

State BodyModel::turn_keeping_head(const State& x, double yaw_rad) const {
  State out = x;
  out[kTorsoYaw] = yaw_rad;
  return keep_head(*this, x, out);
}

double BodyModel::facing_yaw(const Eigen::Vector3d& head_W, const Eigen::Vector3d& camera_W) {
  const Eigen::Vector3d to_camera = camera_W - head_W;
  return std::atan2(-to_camera.x(), -to_camera.z());
}

State BodyModel::neutral_state(double distance_m) const {
  State x = State::Zero();
  // Pelvis about 25 cm below a head-height camera.
  x[kTorsoY] = 0.25;
  x[kTorsoZ] = distance_m;
  x[kShoulderLAbd] = 0.15;
  x[kShoulderRAbd] = 0.15;
  x[kElbowL] = 0.2;
  x[kElbowR] = 0.2;
  config_.limits.clamp(x);
  return x;
}

}  // namespace hmc::model
