// The 14-DOF upper-body state and its joint limits.
//
// Frames: W is the robot/world frame with OpenCV-like axes (x right, y down = gravity,
// z forward from the robot); without a pan-tilt unit W is the (unrectified) left camera frame.
// B is the torso frame, origin at the pelvis centre. At zero orientation B's axes equal W's,
// so the person stands upright (head towards -y) and faces -z, i.e. faces a camera that
// looks along +z at them. In B: +x is the person's left, -y is up, -z is forward.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string_view>

#include "core/config.h"

namespace hmc::model {

inline constexpr int kStateDim = 14;
using State = Eigen::Matrix<double, kStateDim, 1>;

/// Layout of State. Positions in metres (W), angles in radians.
enum StateIndex : int {
  kTorsoX = 0,      ///< pelvis centre x in W, m
  kTorsoY = 1,      ///< pelvis centre y in W, m
  kTorsoZ = 2,      ///< pelvis centre z in W, m
  kTorsoYaw = 3,    ///< turn about W's vertical (y) axis, rad; R_W_B = Ry(yaw) Rx(pitch) Rz(roll)
  kTorsoPitch = 4,  ///< lean about the body's left-right (x) axis, rad; positive leans forward
  kTorsoRoll = 5,   ///< lean about the body's front-back (z) axis, rad
  kShoulderLFlex = 6,  ///< left shoulder flexion: positive raises the arm forwards, rad
  kShoulderLAbd = 7,   ///< left shoulder abduction: positive raises the arm sideways, rad
  kShoulderLRot = 8,   ///< left shoulder internal rotation about the upper-arm axis, rad
  kShoulderRFlex = 9,  ///< right shoulder flexion, rad
  kShoulderRAbd = 10,  ///< right shoulder abduction, rad
  kShoulderRRot = 11,  ///< right shoulder internal rotation, rad
  kElbowL = 12,        ///< left elbow flexion: 0 is straight, rad
  kElbowR = 13,        ///< right elbow flexion, rad
};

/// Names used in logs, CSV headers and config (same order as StateIndex).
inline constexpr std::array<std::string_view, kStateDim> kStateNames{
    "torso_x",        "torso_y",         "torso_z",        "torso_yaw",      "torso_pitch",
    "torso_roll",     "shoulder_l_flex", "shoulder_l_abd", "shoulder_l_rot", "shoulder_r_flex",
    "shoulder_r_abd", "shoulder_r_rot",  "elbow_l",        "elbow_r"};

/// True for the rotational components (indices 3..13).
constexpr bool is_angle(int index) { return index >= kTorsoYaw; }

/// The partitions of the partitioned filters: torso (6 DOF) then arms (8 DOF).
inline constexpr int kTorsoPartitionBegin = 0;
inline constexpr int kTorsoPartitionEnd = 6;  ///< one past the last torso index
inline constexpr int kArmsPartitionBegin = 6;
inline constexpr int kArmsPartitionEnd = 14;

/// Anatomical limits, inclusive, per state component. Position limits bound the working
/// volume in W. Defaults from the ranges of motion in the AAOS "Joint Motion" tables, narrowed
/// where a person facing a robot does not go.
struct JointLimits {
  /// Lower bounds in State order, m or rad.
  std::array<double, kStateDim> min{-3.0, -2.5, 0.3,  -1.6, -0.6, -0.5, -0.9,
                                    -0.3, -1.2, -0.9, -0.3, -1.2, 0.0,  0.0};
  /// Upper bounds in State order, m or rad. The torso pitches forward up to 1.5 rad: a person
  /// picking something off the floor bends hips and spine together to about 90 degrees.
  std::array<double, kStateDim> max{3.0, 2.5, 6.0, 1.6, 1.5, 0.5, 3.1,
                                    2.9, 1.6, 3.1, 2.9, 1.6, 2.6, 2.6};

  /// Clamps a state into the limits, component-wise.
  void clamp(State& x) const;
  /// True when every component is within the limits.
  bool contains(const State& x) const;

  template <typename Archive>
  void serialize(Archive& a) {
    a("min", min);
    a("max", max);
  }
  void validate() const;
};

}  // namespace hmc::model
