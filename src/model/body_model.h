// The tracker's articulated body: a kinematic tree torso -> head, torso -> upper arm ->
// forearm -> hand (x2), fleshed out with truncated cones of elliptical cross-section.
// Units: metres, radians. Frames: see state.h. Thread-safety: BodyModel is immutable after
// construction; pose() is const and may be called from many threads at once.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string_view>

#include "core/config.h"
#include "model/state.h"

namespace hmc::model {

/// Rigid parts, each carrying one truncated cone. Segment frame S: origin at the proximal
/// end; the cone runs along the segment's y axis; cross-section semi-axes along S's x and z.
enum Segment : int {
  kTorsoSeg = 0,
  kHeadSeg,
  kUpperArmL,
  kForearmL,
  kHandL,
  kUpperArmR,
  kForearmR,
  kHandR,
  kSegmentCount
};
inline constexpr std::array<std::string_view, kSegmentCount> kSegmentNames{
    "torso", "head", "upper_arm_l", "forearm_l", "hand_l", "upper_arm_r", "forearm_r", "hand_r"};

/// The scored joints, in the order of every output (DESIGN.md).
enum Joint : int {
  kHeadJoint = 0,
  kShoulderL,
  kElbowLJoint,
  kWristL,
  kShoulderR,
  kElbowRJoint,
  kWristR,
  kTorsoJoint,
  kJointCount
};
inline constexpr std::array<std::string_view, kJointCount> kJointNames{
    "head", "shoulder_l", "elbow_l", "wrist_l", "shoulder_r", "elbow_r", "wrist_r", "torso"};

/// Which parts to project: the torso+head alone (first partition) or everything.
enum class PartMask { kTorsoHead, kFullBody };
constexpr bool segment_in_mask(int segment, PartMask mask) {
  return mask == PartMask::kFullBody || segment == kTorsoSeg || segment == kHeadSeg;
}

/// A truncated cone in its segment frame: axis from y = y0 to y = y1; the cross-section is an
/// ellipse with semi-axes r(y) along x and depth_ratio * r(y) along z, r linear in y. A constant
/// depth ratio keeps the cone an affine image of a circular cone, so its occluding contours
/// from any viewpoint are two straight rulings (closed form).
struct Cone {
  double y0 = 0.0;           ///< proximal end along segment y, m
  double y1 = 0.0;           ///< distal end along segment y, m
  double r0 = 0.0;           ///< semi-axis along x at y0, m
  double r1 = 0.0;           ///< semi-axis along x at y1, m
  double depth_ratio = 1.0;  ///< semi-axis along z over semi-axis along x
};

/// Segment lengths and radii of the average adult (config/body/average.yaml has sources).
struct BodyShape {
  /// Pelvis centre to the shoulder (glenohumeral) line, vertical, m.
  double pelvis_to_shoulder = 0.47;
  /// Pelvis centre to the base of the neck (C7), m; the torso cone ends here.
  double pelvis_to_neck = 0.52;
  /// Half the distance between the glenohumeral centres, m.
  double shoulder_half_width = 0.18;
  /// Neck base to the head centre, m.
  double neck_to_head_centre = 0.16;
  /// Head centre to the centroid of the face's and the front of the neck's skin, down the head
  /// frame (towards the neck), m. Hair covers the crown and the neck's skin joins the face's
  /// blob, so the skin cues see the head's skin below its centre, and a head scored at its
  /// centre sank by that much (config/body/average.yaml).
  double face_skin_down = 0.04;
  /// The same centroid's offset forward, towards the face, m. The face is the head's front, but
  /// the offset ties the head's place to the torso yaw, which the cues resolve poorly, and cost
  /// accuracy (docs/experiments.md), so the depth is left to cue 3d.
  double face_skin_forward = 0.0;
  /// Head semi-axes: width, height, depth, m.
  double head_half_width = 0.078;
  double head_half_height = 0.115;
  double head_half_depth = 0.095;
  /// Torso half-widths at the pelvis and at the neck base, m.
  double torso_bottom_half_width = 0.16;
  double torso_top_half_width = 0.15;
  /// Torso depth over width (the same at both ends, so the cone is an affine image of a
  /// circular one and its contours stay straight), unitless.
  double torso_depth_ratio = 0.68;
  /// Shoulder to elbow, m.
  double upper_arm_length = 0.30;
  /// Elbow to wrist, m.
  double forearm_length = 0.25;
  /// Wrist to fingertip, m.
  double hand_length = 0.18;
  /// Where the hand's skin centres (the palm centre the skin cues look for), as a fraction of
  /// hand_length from the wrist, unitless: a relaxed hand curls its fingers into the palm, and
  /// an open hand's centre put the estimated wrists short along the forearm.
  double palm_centre_fraction = 0.25;
  /// Radii at the shoulder, elbow, wrist and fingertips, m.
  double shoulder_radius = 0.050;
  double elbow_radius = 0.040;
  double wrist_radius = 0.030;
  double fingertip_radius = 0.022;

  template <typename Archive>
  void serialize(Archive& a) {
    const config::Range len{0.01, 1.5};
    const config::Range rad{0.005, 0.5};
    a("pelvis_to_shoulder", pelvis_to_shoulder, len);
    a("pelvis_to_neck", pelvis_to_neck, len);
    a("shoulder_half_width", shoulder_half_width, len);
    a("neck_to_head_centre", neck_to_head_centre, len);
    a("face_skin_down", face_skin_down, config::Range{-0.2, 0.2});
    a("face_skin_forward", face_skin_forward, config::Range{-0.2, 0.2});
    a("head_half_width", head_half_width, rad);
    a("head_half_height", head_half_height, rad);
    a("head_half_depth", head_half_depth, rad);
    a("torso_bottom_half_width", torso_bottom_half_width, rad);
    a("torso_top_half_width", torso_top_half_width, rad);
    a("torso_depth_ratio", torso_depth_ratio, config::Range{0.2, 1.5});
    a("upper_arm_length", upper_arm_length, len);
    a("forearm_length", forearm_length, len);
    a("hand_length", hand_length, len);
    a("palm_centre_fraction", palm_centre_fraction, config::Range{0.0, 1.0});
    a("shoulder_radius", shoulder_radius, rad);
    a("elbow_radius", elbow_radius, rad);
    a("wrist_radius", wrist_radius, rad);
    a("fingertip_radius", fingertip_radius, rad);
  }
  void validate() const;
};

/// The model config: shape and limits.
struct BodyModelConfig {
  BodyShape shape;
  JointLimits limits;
  template <typename Archive>
  void serialize(Archive& a) {
    a("shape", shape);
    a("limits", limits);
  }
};

/// Forward kinematics result. All in W.
struct Pose {
  std::array<Eigen::Isometry3d, kSegmentCount> T_W_S;       ///< segment frames
  std::array<Eigen::Vector3d, kJointCount> joints;          ///< scored joints, m
  Eigen::Vector3d face_skin = Eigen::Vector3d::Zero();      ///< face skin centroid (blob), m
  Eigen::Vector3d hand_centre_l = Eigen::Vector3d::Zero();  ///< palm centre (skin blob), m
  Eigen::Vector3d hand_centre_r = Eigen::Vector3d::Zero();
};

enum class Arm { kLeft, kRight };

/// The state indices of an arm's four angles: flexion, abduction, rotation, elbow.
constexpr std::array<int, 4> arm_indices(Arm arm) {
  if (arm == Arm::kLeft) return {kShoulderLFlex, kShoulderLAbd, kShoulderLRot, kElbowL};
  return {kShoulderRFlex, kShoulderRAbd, kShoulderRRot, kElbowR};
}

/// d p_W / d x of a point in W: column k is the point's velocity for a unit rate of x[k],
/// m per m (torso position) or m per rad (angles).
using PointJacobian = Eigen::Matrix<double, 3, kStateDim>;

class BodyModel {
 public:
  explicit BodyModel(const BodyModelConfig& config = {});

  /// Forward kinematics into caller-owned `out` (no allocation).
  void pose(const State& x, Pose& out) const;
  Pose pose(const State& x) const {
    Pose p;
    pose(x, p);
    return p;
  }

  /// The torso frame of `x` in W: pose()'s T_W_S[kTorsoSeg].
  Eigen::Isometry3d torso_frame(const State& x) const;

  /// The palm centre of `arm` in W, m, for `x` with its torso frame `T_W_B` (torso_frame(x)):
  /// the same bits as pose()'s hand_centre_l/_r, at a third of its cost, for solvers that move
  /// one arm of a fixed torso.
  Eigen::Vector3d hand_centre(const Eigen::Isometry3d& T_W_B, const State& x, Arm arm) const;

  /// The Jacobian of the point `p_W` (W, m) rigidly attached to `segment` of the pose `pose`
  /// (= pose(x)): the torso's translation moves it one for one, each angle from the pelvis to
  /// the segment turns it about that joint's axis through the joint; the other arm's columns are
  /// zero. Closed form, to finite differences of pose() (body_model_test). Allocates nothing.
  void point_jacobian(const State& x, const Pose& pose, Segment segment, const Eigen::Vector3d& p_W,
                      PointJacobian& J) const;

  /// The cone of each segment, in its segment frame.
  const std::array<Cone, kSegmentCount>& cones() const { return cones_; }
  const BodyModelConfig& config() const { return config_; }
  const JointLimits& limits() const { return config_.limits; }

  /// A plausible upright standing pose, arms hanging, facing a camera at the W origin from
  /// `distance_m` along +z.
  State neutral_state(double distance_m = 2.5) const;

  /// `x` with the torso pitched by `lean_rad` more (positive forward) and the pelvis moved so
  /// that the head centre stays where it was in W; arms keep their joint angles. Not clamped
  /// to the limits.
  State lean_keeping_head(const State& x, double lean_rad) const;

  /// `x` with the torso yaw set to `yaw_rad` and the pelvis moved so that the head centre stays
  /// where it was in W; arms keep their joint angles. Not clamped to the limits.
  State turn_keeping_head(const State& x, double yaw_rad) const;

  /// The torso yaw at which a person with the head centre at `head_W` faces a camera centred
  /// at `camera_W` (both in W, m), rad: at yaw psi the chest faces (-sin psi, -cos psi) in W's
  /// (x, z).
  static double facing_yaw(const Eigen::Vector3d& head_W, const Eigen::Vector3d& camera_W);

 private:
  /// The upper arm, forearm and hand frames of `arm` in W, given the torso frame.
  void arm_frames(const Eigen::Isometry3d& T_W_B, const State& x, Arm arm,
                  Eigen::Isometry3d& T_W_upper, Eigen::Isometry3d& T_W_fore,
                  Eigen::Isometry3d& T_W_hand) const;

  BodyModelConfig config_;
  std::array<Cone, kSegmentCount> cones_{};
};

/// Elementary rotations (right-handed, radians).
Eigen::Matrix3d rot_x(double a);
Eigen::Matrix3d rot_y(double a);
Eigen::Matrix3d rot_z(double a);

}  // namespace hmc::model
