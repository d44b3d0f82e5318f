// A motion placed in front of the rig and resampled to any time: the input of the renderer
// (every BVH joint, for drawing all body parts) and of truth.csv (the scored joints).
//
// Frames. F is the motion's own frame (BVH world, y up). W is the robot frame of
// model/state.h (x right, y down, z forward); with no PTU it is the left camera frame. The
// person is placed so that at heading 0 they face the camera (their forward is -z in W, their
// left is +x in W, up is -y), their mean pelvis centre sits `distance_m` along +z, and their
// lowest foot point over the clip is on a floor `camera_height_m` below W's origin (the left
// camera without a PTU; y = +camera_height_m in W). F must be y-up, as both supported BVH
// families are. Heading follows the State's yaw: R_W_person = Ry(heading_rad).
//
// Time. sample(t) interpolates the BVH frames (slerp of each joint's local rotation, lerp of
// local translations, then forward kinematics), so bone lengths stay exact at any output
// rate. Beyond the end the clip plays backwards and forwards again (ping-pong), so any
// output length is continuous. PlacementConfig::start_s shifts the clip: sample(t) shows
// clip time t + start_s.
//
// Variety (PlacementConfig): segment scales change the skeleton's proportions before the
// stature scale (bone lengths stay constant over time); mirror reflects the whole motion
// across the person's mean sagittal plane and swaps the map's left/right points.
//
// Built-in procedural motions (sim/world/procedural.h) are Bvh values too, so one Motion
// serves both. Thread-safety: Motion is immutable after construction; sample() is const and
// reentrant (callers own the MotionFrame).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "model/body_model.h"
#include "sim/world/bvh.h"
#include "sim/world/skeleton_map.h"

namespace hmc::sim {

/// Lengths of the body's segments relative to the BVH file's own skeleton (1 keeps it), found
/// through the skeleton map's joints: each scales the local offsets of the BVH joints of that
/// segment, before the uniform stature scale of PlacementConfig::subject_height_m.
struct SegmentScales {
  /// Spine from the pelvis joint up to the chest joint (the shoulder girdle moves with it),
  /// unitless.
  double torso = 1.0;
  /// Neck joint up to the head joint, unitless.
  double neck = 1.0;
  /// Spine to shoulder joints (clavicles; on the first bone only its sideways part, so the
  /// shoulders widen without rising), unitless.
  double shoulder_breadth = 1.0;
  /// Shoulder to elbow joint, unitless.
  double upper_arm = 1.0;
  /// Elbow to wrist joint, unitless.
  double forearm = 1.0;
  /// Everything below the wrist joint (fingers, hand tip and thumb points), unitless.
  double hand = 1.0;
  /// Hip joint down to the toes (thigh, shin, foot); the hip joints stay where they are,
  /// unitless.
  double leg = 1.0;

  bool is_identity() const {
    return torso == 1.0 && neck == 1.0 && shoulder_breadth == 1.0 && upper_arm == 1.0 &&
           forearm == 1.0 && hand == 1.0 && leg == 1.0;
  }

  template <typename Archive>
  void serialize(Archive& a) {
    const config::Range r{0.5, 1.8};
    a("torso", torso, r);
    a("neck", neck, r);
    a("shoulder_breadth", shoulder_breadth, r);
    a("upper_arm", upper_arm, r);
    a("forearm", forearm, r);
    a("hand", hand, r);
    a("leg", leg, r);
  }
};

struct PlacementConfig {
  /// Distance along W's z (forward from the rig) of the mean pelvis centre, m.
  double distance_m = 2.5;
  /// Sideways shift of the person along W's x, m.
  double lateral_m = 0.0;
  /// Turn of the person about W's vertical axis, as the State's torso yaw (R = Ry(heading));
  /// 0 faces the camera, rad.
  double heading_rad = 0.0;
  /// Height of W's origin (the camera without a PTU) above the floor, m.
  double camera_height_m = 1.3;
  /// Standing height the skeleton is scaled to; 0 keeps the file's own size, m.
  double subject_height_m = 0.0;
  /// Mirror the motion left-right (reflect it across the person's mean sagittal plane) and swap
  /// the map's left and right points, so `left` still names the person's own left.
  bool mirror = false;
  /// Time into the clip shown at t = 0: sample(t) shows the clip at t + start_s, s.
  double start_s = 0.0;
  /// Body proportions, applied before the stature scale.
  SegmentScales segments;

  template <typename Archive>
  void serialize(Archive& a) {
    a("distance_m", distance_m, config::Range{0.5, 8.0});
    a("lateral_m", lateral_m, config::Range{-4.0, 4.0});
    a("heading_rad", heading_rad, config::Range{-3.2, 3.2});
    a("camera_height_m", camera_height_m, config::Range{0.2, 2.5});
    a("subject_height_m", subject_height_m, config::Range{0.0, 2.5});
    a("mirror", mirror);
    a("start_s", start_s, config::Range{0.0, 3600.0});
    a("segments", segments);
  }
};

/// The map's points (scored joints first, in model::Joint order), W, m.
using Points = std::array<Eigen::Vector3d, kPointCount>;

/// The skeleton a motion moves, for the renderer: one entry per BVH joint, parents first.
struct MotionJoint {
  std::string name;  ///< the BVH joint name
  int parent = -1;   ///< index into Motion::joints(), -1 for the root
  /// End Site offset in the joint's local frame, m (already scaled); nullopt without one.
  std::optional<Eigen::Vector3d> end_site;
};

/// One instant of a placed motion. Sized by Motion::sample on first use, then reused.
struct MotionFrame {
  double t_s = 0.0;  ///< the time sampled, s
  /// Per BVH joint (Motion::joints() order): rotation = the joint's local axes in W,
  /// translation = the joint's position in W, m. Local axes differ between skeleton families
  /// (x along the bone for Bandai Namco, y for CC_Base_*); use positions where you can.
  /// Mirrored, joint j is the file's joint j reflected (so the file's right hand joint is the
  /// person's left hand) and the rotation part is a reflection (determinant -1), so that
  /// T * offset still maps the joint's local offsets to their mirrored positions.
  std::vector<Eigen::Isometry3d> T_W_joint;
  /// Per BVH joint: its End Site position in W, m (equal to the joint position without one).
  std::vector<Eigen::Vector3d> end_site_W;
  /// The skeleton map's points in W, m: scored joints, then the renderer's anchors.
  Points points;

  /// The scored joints (model::kJointNames order) in W, m, for truth.csv.
  std::array<Eigen::Vector3d, model::kJointCount> scored_joints() const {
    std::array<Eigen::Vector3d, model::kJointCount> out;
    for (int j = 0; j < model::kJointCount; ++j) out[j] = points[j];
    return out;
  }
};

class Motion {
 public:
  /// Binds `map` to `bvh` (dropping the map's leading frames), measures the skeleton and
  /// places it. Throws std::runtime_error naming the file when the map does not fit, no frames
  /// are left, or the skeleton's size is implausible for the map's unit scale.
  Motion(const Bvh& bvh, const SkeletonMap& map, const PlacementConfig& placement = {});

  /// The joints of the BVH skeleton (the index space of MotionFrame).
  const std::vector<MotionJoint>& joints() const { return joints_; }
  /// Index of the BVH joint called `name`, or -1.
  int find_joint(const std::string& name) const;

  /// Length of the clip (first to last used frame), s.
  double duration_s() const { return frame_time_ * static_cast<double>(frame_count_ - 1); }
  /// Frames of the clip after the skipped leading ones.
  int source_frame_count() const { return frame_count_; }
  double source_frame_time_s() const { return frame_time_; }
  /// Output frames covering the clip once at `fps` (frames at k / fps, k = 0..n-1).
  int frame_count_at(double fps) const;

  /// The placed skeleton at time t (s). `out` is resized on first use and then reused.
  void sample(double t_s, MotionFrame& out) const;

  /// Standing height of the file's skeleton (highest head top above the floor over the clip,
  /// after the segment scales, before the uniform scale), m.
  double natural_height_m() const { return natural_height_; }
  /// The uniform scale applied to the skeleton (subject height / natural height, or 1).
  double scale() const { return scale_; }
  /// The transform from F (metres, unscaled) into W, without the scale: p_W = T_W_F *
  /// (scale() * p_F) is what sample() applies.
  const Eigen::Isometry3d& T_W_F() const { return T_W_F_; }
  const std::string& map_name() const { return map_.map().name; }
  const std::string& source() const { return source_; }

 private:
  void local_pose(double t_s, std::vector<Eigen::Isometry3d>& T_F_joint) const;

  std::string source_;
  ResolvedMap map_;
  std::vector<MotionJoint> joints_;
  std::vector<int> parents_;
  double frame_time_ = 1.0 / 30.0;
  int frame_count_ = 0;
  /// Per frame, per joint local rotation and translation (m, unscaled).
  std::vector<Eigen::Quaterniond> local_rotations_;
  std::vector<Eigen::Vector3d> local_translations_;
  double natural_height_ = 0.0;
  double scale_ = 1.0;
  Eigen::Isometry3d T_W_F_ = Eigen::Isometry3d::Identity();
  double start_s_ = 0.0;
  /// Mirroring: the reflection p -> p - 2 n (n.p - d) in F (n the person's mean left, d = n.c
  /// for the mean pelvis centre c), and its linear part M = I - 2 n n^T.
  bool mirror_ = false;
  Eigen::Vector3d mirror_n_F_ = Eigen::Vector3d::UnitX();
  double mirror_d_F_ = 0.0;
  Eigen::Matrix3d mirror_M_F_ = Eigen::Matrix3d::Identity();
};

/// Opens the motion a tool names: a BVH file when `source` ends in ".bvh" (any case), else a
/// procedural motion name (procedural.h) `procedural_duration_s` long. The skeleton map is
/// the one called `skeleton`, or when that is empty the one whose joint names the file has,
/// from the maps in `skeleton_dir` (config/skeletons). Throws std::runtime_error /
/// std::invalid_argument with the file, map or name at fault.
Motion open_motion(const std::string& source, const std::filesystem::path& skeleton_dir,
                   const PlacementConfig& placement = {}, const std::string& skeleton = "",
                   double procedural_duration_s = 20.0);

/// The points of every used frame of `bvh` in its own frame F, m (no placement, no scale).
/// For tests and for measuring bone lengths.
std::vector<Points> bvh_points(const Bvh& bvh, const SkeletonMap& map);

}  // namespace hmc::sim
