#include "sim/world/motion.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "sim/world/procedural.h"

namespace hmc::sim {
namespace {

int first_used_frame(const Bvh& bvh, const SkeletonMap& map) {
  return std::min(map.skip_leading_frames, bvh.frame_count());
}

// How the segment scales act on one skeleton, per joint: a linear map on the joint's local
// translation (the bone from its parent), and a factor on what hangs off the joint (its End
// Site, the map offsets attached to it, and joints off the map's chains such as twist bones,
// fingers and toes, which follow the segment they hang from).
struct SegmentScaling {
  std::vector<Eigen::Matrix3d> offset;
  std::vector<double> outgoing;
};

SegmentScaling segment_scaling(const Bvh& bvh, const SkeletonMap& map, const SegmentScales& scales,
                               int frame) {
  const int n = bvh.joint_count();
  const std::vector<BvhJoint>& joints = bvh.joints();
  // The map's joint of a point (ResolvedMap has checked that the file has it).
  auto key = [&](Point p) { return bvh.find(map.points[p].joints.front()); };
  auto is_ancestor = [&](int a, int j) {
    for (; j >= 0; j = joints[j].parent) {
      if (j == a) return true;
    }
    return false;
  };
  auto lowest_common_ancestor = [&](int a, int b) {
    for (; a >= 0; a = joints[a].parent) {
      if (is_ancestor(a, b)) return a;
    }
    return -1;
  };
  std::vector<double> bone(n, 1.0);
  std::vector<bool> on_path(n, false);
  // Joints strictly below `from` down to `to` (inclusive) belong to one segment.
  auto assign = [&](int from, int to, double factor, const char* segment) {
    if (from < 0 || to < 0 || !is_ancestor(from, to)) {
      throw std::runtime_error(
          bvh.source() + ": segment scale '" + segment + "' needs joint '" +
          (to >= 0 ? joints[to].name : std::string("?")) + "' below joint '" +
          (from >= 0 ? joints[from].name : std::string("?")) + "' (skeleton map '" + map.name +
          "'); leave placement.segments at 1 for this skeleton or fix the map");
    }
    for (int j = to; j != from; j = joints[j].parent) {
      on_path[j] = true;
      bone[j] = factor;
    }
  };
  const int head = key(kPHeadBase), neck = key(kPNeck), chest = key(kPChest);
  const int pelvis =
      lowest_common_ancestor(lowest_common_ancestor(key(kPHipL), key(kPHipR)), chest);
  assign(pelvis, chest, scales.torso, "torso");
  assign(neck, head, scales.neck, "neck");
  std::vector<double> region_override(n, 0.0);  // 0: none
  region_override[chest] = 1.0;
  region_override[head] = 1.0;  // the head's size is the renderer's SubjectConfig::head_scale
  std::array<int, 2> clavicle_root{-1, -1}, branch{-1, -1};
  for (int side = 0; side < 2; ++side) {
    const int shoulder = key(side == 0 ? kPShoulderL : kPShoulderR);
    const int elbow = key(side == 0 ? kPElbowL : kPElbowR);
    const int wrist = key(side == 0 ? kPWristL : kPWristR);
    // The clavicle chain leaves the spine (the head joint's ancestors) somewhere above it.
    int b = shoulder, below = -1;
    while (b >= 0 && !is_ancestor(b, head)) {
      below = b;
      b = joints[b].parent;
    }
    assign(b, shoulder, scales.shoulder_breadth, "shoulder_breadth");
    branch[side] = b;
    clavicle_root[side] = below;
    assign(shoulder, elbow, scales.upper_arm, "upper_arm");
    assign(elbow, wrist, scales.forearm, "forearm");
    region_override[shoulder] = scales.upper_arm;
    region_override[elbow] = scales.forearm;
    region_override[wrist] = scales.hand;
    const int hip = key(side == 0 ? kPHipL : kPHipR);
    const int ankle = key(side == 0 ? kPAnkleL : kPAnkleR);
    assign(hip, key(side == 0 ? kPKneeL : kPKneeR), scales.leg, "leg");
    assign(hip, ankle, scales.leg, "leg");
    region_override[hip] = scales.leg;
    region_override[ankle] = scales.leg;
  }
  SegmentScaling out;
  out.offset.assign(n, Eigen::Matrix3d::Identity());
  out.outgoing.assign(n, 1.0);
  for (int j = 0; j < n; ++j) {
    const int parent = joints[j].parent;
    if (!on_path[j]) bone[j] = parent >= 0 ? out.outgoing[parent] : 1.0;
    out.offset[j] = bone[j] * Eigen::Matrix3d::Identity();
    out.outgoing[j] = region_override[j] > 0 ? region_override[j] : bone[j];
  }
  // The first clavicle bone also rises from the chest to the shoulder line: widen only its
  // sideways part (along the left-right difference of the two bones), or the shoulders rise.
  if (branch[0] == branch[1] && clavicle_root[0] >= 0 && clavicle_root[1] >= 0 &&
      clavicle_root[0] != clavicle_root[1]) {
    std::vector<Eigen::Isometry3d> locals;
    bvh.local_transforms(frame, map.unit_scale, locals);
    const Eigen::Vector3d across =
        locals[clavicle_root[0]].translation() - locals[clavicle_root[1]].translation();
    if (across.norm() > 1e-6) {
      const Eigen::Vector3d a = across.normalized();
      for (const int c : clavicle_root) {
        out.offset[c] =
            Eigen::Matrix3d::Identity() + (scales.shoulder_breadth - 1.0) * a * a.transpose();
      }
    }
  }
  return out;
}

}  // namespace

std::vector<Points> bvh_points(const Bvh& bvh, const SkeletonMap& map) {
  const ResolvedMap resolved(map, bvh);
  std::vector<Eigen::Isometry3d> globals;
  std::vector<Points> out;
  out.reserve(bvh.frame_count());
  for (int i = first_used_frame(bvh, map); i < bvh.frame_count(); ++i) {
    bvh.forward_kinematics(i, map.unit_scale, globals);
    Points p;
    resolved.evaluate(globals, p);
    out.push_back(p);
  }
  return out;
}

Motion::Motion(const Bvh& bvh, const SkeletonMap& map, const PlacementConfig& placement)
    : source_(bvh.source()), map_(map, bvh), frame_time_(bvh.frame_time_s()) {
  const int first = first_used_frame(bvh, map);
  frame_count_ = bvh.frame_count() - first;
  if (frame_count_ <= 0) {
    throw std::runtime_error(bvh.source() + ": no motion frames (the file has " +
                             std::to_string(bvh.frame_count()) + ", map '" + map.name + "' skips " +
                             std::to_string(map.skip_leading_frames) + ")");
  }
  const int n_joints = bvh.joint_count();
  joints_.resize(n_joints);
  parents_.resize(n_joints);
  for (int j = 0; j < n_joints; ++j) {
    const BvhJoint& b = bvh.joints()[j];
    joints_[j].name = b.name;
    joints_[j].parent = b.parent;
    parents_[j] = b.parent;
  }

  // Segment scales: every frame's bone offsets, and the map's offsets hung on scaled joints.
  const bool segments_scaled = !placement.segments.is_identity();
  SegmentScaling scaling;
  if (segments_scaled) {
    scaling = segment_scaling(bvh, map, placement.segments, first);
    SkeletonMap scaled_map = map;
    for (JointRef& r : scaled_map.points) {
      const double k = scaling.outgoing[bvh.find(r.joints.front())];
      for (double& o : r.offset) o *= k;
    }
    map_ = ResolvedMap(scaled_map, bvh);
  }

  // Local transforms per frame, and the map's points in F for measuring and placing.
  local_rotations_.resize(static_cast<std::size_t>(frame_count_) * n_joints);
  local_translations_.resize(local_rotations_.size());
  std::vector<Eigen::Isometry3d> locals;
  std::vector<Eigen::Isometry3d> globals(n_joints);
  std::vector<Points> raw(frame_count_);
  for (int f = 0; f < frame_count_; ++f) {
    bvh.local_transforms(first + f, map.unit_scale, locals);
    for (int j = 0; j < n_joints; ++j) {
      if (segments_scaled && parents_[j] >= 0) {
        locals[j].translation() = scaling.offset[j] * locals[j].translation();
      }
      const std::size_t k = static_cast<std::size_t>(f) * n_joints + j;
      local_rotations_[k] = Eigen::Quaterniond(locals[j].linear()).normalized();
      local_translations_[k] = locals[j].translation();
      globals[j] = parents_[j] < 0 ? locals[j] : globals[parents_[j]] * locals[j];
    }
    map_.evaluate(globals, raw[f]);
  }

  // Floor: the lowest foot point over the clip, less the height of the joints above the sole.
  double floor_y = std::numeric_limits<double>::infinity();
  double top_y = -std::numeric_limits<double>::infinity();
  for (const Points& p : raw) {
    for (int k : {kPAnkleL, kPAnkleR, kPToeL, kPToeR}) floor_y = std::min(floor_y, p[k].y());
    top_y = std::max(top_y, p[kPHeadTop].y());
  }
  floor_y -= 0.04;
  natural_height_ = top_y - floor_y;
  if (!(natural_height_ > 0.5 && natural_height_ < 3.0)) {
    throw std::runtime_error(bvh.source() + ": implausible standing height " +
                             std::to_string(natural_height_) + " m with unit_scale " +
                             std::to_string(map.unit_scale) + " of skeleton map '" + map.name +
                             "'; is this the right map (--skeleton) for this file?");
  }
  scale_ = placement.subject_height_m > 0 ? placement.subject_height_m / natural_height_ : 1.0;
  const double s = scale_;
  for (int j = 0; j < n_joints; ++j) {
    const BvhJoint& b = bvh.joints()[j];
    if (!b.has_end_site) continue;
    Eigen::Vector3d e = b.end_site * map.unit_scale;
    if (segments_scaled) e *= scaling.outgoing[j];
    joints_[j].end_site = e * s;
  }

  // Facing: the mean hip and shoulder lines give the person's left; forward = left x up.
  const Eigen::Vector3d up_F = Eigen::Vector3d::UnitY();
  Eigen::Vector3d left = Eigen::Vector3d::Zero();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Points& p : raw) {
    left += (p[kPHipL] - p[kPHipR]) + (p[kPShoulderL] - p[kPShoulderR]);
    centre += p[kPTorso];
  }
  centre /= static_cast<double>(raw.size());
  left.y() = 0.0;
  if (left.norm() < 1e-9) left = Eigen::Vector3d::UnitX();
  left.normalize();
  const Eigen::Vector3d forward_F = left.cross(up_F);
  // F -> W: a half turn about x makes up -y; then a turn about W's y brings the person's
  // forward to Ry(heading) * (0, 0, -1).
  const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d forward_flipped = flip * forward_F;
  const double yaw_now = std::atan2(forward_flipped.x(), forward_flipped.z());
  const double yaw_want =
      std::atan2(-std::sin(placement.heading_rad), -std::cos(placement.heading_rad));
  const Eigen::Matrix3d R_W_F =
      Eigen::AngleAxisd(yaw_want - yaw_now, Eigen::Vector3d::UnitY()).matrix() * flip;
  // The mean pelvis goes to (lateral, -, distance); the floor to y = camera height.
  centre.y() = floor_y;
  const Eigen::Vector3d origin_W(placement.lateral_m, placement.camera_height_m,
                                 placement.distance_m);
  T_W_F_.linear() = R_W_F;
  T_W_F_.translation() = origin_W - R_W_F * (s * centre);
  start_s_ = placement.start_s;
  // Reflected across the vertical plane through the mean pelvis with the mean left as normal,
  // the (relabelled) hip and shoulder lines keep their mean direction: the facing holds.
  mirror_ = placement.mirror;
  mirror_n_F_ = left;
  mirror_d_F_ = left.dot(centre);
  mirror_M_F_ = Eigen::Matrix3d::Identity() - 2.0 * left * left.transpose();
}

int Motion::find_joint(const std::string& name) const {
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    if (joints_[j].name == name) return static_cast<int>(j);
  }
  return -1;
}

int Motion::frame_count_at(double fps) const {
  if (!(fps > 0)) throw std::invalid_argument("Motion::frame_count_at: fps must be positive");
  return static_cast<int>(std::floor(duration_s() * fps + 1e-9)) + 1;
}

void Motion::local_pose(double t_s, std::vector<Eigen::Isometry3d>& T_F_joint) const {
  const int n_joints = static_cast<int>(joints_.size());
  T_F_joint.resize(n_joints);
  int i = 0;
  double w = 0.0;
  if (frame_count_ > 1) {
    // Ping-pong: 0 .. n-1 .. 0 .. n-1 ...
    const double last = frame_count_ - 1;
    double u = std::fmod(std::max(0.0, t_s) / frame_time_, 2.0 * last);
    if (u > last) u = 2.0 * last - u;
    i = std::min(static_cast<int>(std::floor(u)), frame_count_ - 2);
    w = u - i;
  }
  const int i1 = frame_count_ > 1 ? i + 1 : i;
  for (int j = 0; j < n_joints; ++j) {
    const std::size_t a = static_cast<std::size_t>(i) * n_joints + j;
    const std::size_t b = static_cast<std::size_t>(i1) * n_joints + j;
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.linear() = local_rotations_[a].slerp(w, local_rotations_[b]).toRotationMatrix();
    local.translation() = (1.0 - w) * local_translations_[a] + w * local_translations_[b];
    T_F_joint[j] = parents_[j] < 0 ? local : T_F_joint[parents_[j]] * local;
  }
}

void Motion::sample(double t_s, MotionFrame& out) const {
  out.t_s = t_s;
  local_pose(t_s + start_s_, out.T_W_joint);  // T_F_joint, m, unscaled: converted below
  map_.evaluate(out.T_W_joint, out.points);
  const std::size_t n = joints_.size();
  out.end_site_W.resize(n);
  if (!mirror_) {
    for (auto& p : out.points) p = T_W_F_ * (scale_ * p);
    for (std::size_t j = 0; j < n; ++j) {
      Eigen::Isometry3d& T = out.T_W_joint[j];
      T.translation() = T_W_F_ * (scale_ * T.translation());
      T.linear() = T_W_F_.linear() * T.linear();
      out.end_site_W[j] = joints_[j].end_site ? T * *joints_[j].end_site : T.translation();
    }
    return;
  }
  auto reflect = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return p - 2.0 * (mirror_n_F_.dot(p) - mirror_d_F_) * mirror_n_F_;
  };
  for (auto& p : out.points) p = T_W_F_ * (scale_ * reflect(p));
  // The reflected right side is the person's left now.
  for (const auto& [l, r] :
       {std::pair{kPShoulderL, kPShoulderR}, std::pair{kPElbowL, kPElbowR},
        std::pair{kPWristL, kPWristR}, std::pair{kPClavicleL, kPClavicleR},
        std::pair{kPHandTipL, kPHandTipR}, std::pair{kPThumbL, kPThumbR}, std::pair{kPHipL, kPHipR},
        std::pair{kPKneeL, kPKneeR}, std::pair{kPAnkleL, kPAnkleR}, std::pair{kPToeL, kPToeR}}) {
    std::swap(out.points[l], out.points[r]);
  }
  const Eigen::Matrix3d R_W_F_mirrored = T_W_F_.linear() * mirror_M_F_;
  for (std::size_t j = 0; j < n; ++j) {
    Eigen::Isometry3d& T = out.T_W_joint[j];
    T.translation() = T_W_F_ * (scale_ * reflect(T.translation()));
    T.linear() = R_W_F_mirrored * T.linear();
    out.end_site_W[j] = joints_[j].end_site ? T * *joints_[j].end_site : T.translation();
  }
}

Motion open_motion(const std::string& source, const std::filesystem::path& skeleton_dir,
                   const PlacementConfig& placement, const std::string& skeleton,
                   double procedural_duration_s) {
  std::string extension = std::filesystem::path(source).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const Bvh bvh = extension == ".bvh" ? load_bvh(source)
                                      : make_procedural_motion(source, procedural_duration_s);
  const std::vector<SkeletonMap> maps = load_skeleton_maps(skeleton_dir);
  const SkeletonMap& map =
      skeleton.empty() ? pick_skeleton_map(bvh, maps) : find_skeleton_map(skeleton, maps);
  return Motion(bvh, map, placement);
}

}  // namespace hmc::sim
