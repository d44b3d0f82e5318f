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

  // Local transforms per frame, and the map's points in F for measuring and placing.
  local_rotations_.resize(static_cast<std::size_t>(frame_count_) * n_joints);
  local_translations_.resize(local_rotations_.size());
  std::vector<Eigen::Isometry3d> locals;
  std::vector<Eigen::Isometry3d> globals(n_joints);
  std::vector<Points> raw(frame_count_);
  for (int f = 0; f < frame_count_; ++f) {
    bvh.local_transforms(first + f, map.unit_scale, locals);
    for (int j = 0; j < n_joints; ++j) {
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
    if (b.has_end_site) joints_[j].end_site = b.end_site * map.unit_scale * s;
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
  local_pose(t_s, out.T_W_joint);  // T_F_joint, m, unscaled: converted in place below
  map_.evaluate(out.T_W_joint, out.points);
  for (auto& p : out.points) p = T_W_F_ * (scale_ * p);
  const std::size_t n = joints_.size();
  out.end_site_W.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    Eigen::Isometry3d& T = out.T_W_joint[j];
    T.translation() = T_W_F_ * (scale_ * T.translation());
    T.linear() = T_W_F_.linear() * T.linear();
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
