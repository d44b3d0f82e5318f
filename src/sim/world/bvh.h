// A general BVH (Biovision hierarchy) reader with full forward kinematics.
//
// Any channel count and order per joint (translation and rotation channels in any order, as
// the file lists them), `End Site`s, any frame time. Rotations are applied in the order the
// channels are listed (intrinsic: for "Zrotation Xrotation Yrotation" the local rotation is
// Rz * Rx * Ry), which is how every BVH exporter we know writes them; rest orientations baked
// into the rotations (Bandai Namco) need nothing special. Positions are converted to metres
// with the caller's unit scale. Frames: the file's own world frame (usually y up), called F.
// Thread-safety: Bvh is immutable after loading; all const methods are reentrant.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

namespace hmc::sim {

enum class BvhChannel { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

struct BvhJoint {
  std::string name;
  int parent = -1;                                   ///< index, -1 for a root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< from the parent, file units
  std::vector<BvhChannel> channels;
  int channel_begin = 0;  ///< index of the first channel of this joint in a frame row
  bool has_end_site = false;
  Eigen::Vector3d end_site = Eigen::Vector3d::Zero();  ///< End Site offset, file units
};

class Bvh {
 public:
  Bvh() = default;
  /// Builds a motion in memory (procedural motions). Joints are listed parents first;
  /// `frames` rows have `channel_count()` values in file units and degrees. Throws
  /// std::runtime_error naming `source` when a row has the wrong length, a parent comes after
  /// its child, or the frame time is not positive.
  Bvh(std::vector<BvhJoint> joints, double frame_time_s, std::vector<std::vector<double>> frames,
      std::string source);

  const std::vector<BvhJoint>& joints() const { return joints_; }
  int joint_count() const { return static_cast<int>(joints_.size()); }
  /// Index of the joint called `name`, or -1.
  int find(const std::string& name) const;
  int channel_count() const { return channel_count_; }
  int frame_count() const { return static_cast<int>(frames_.size()); }
  double frame_time_s() const { return frame_time_; }
  double duration_s() const { return frame_time_ * frame_count(); }
  const std::vector<double>& frame(int i) const { return frames_.at(i); }
  const std::string& source() const { return source_; }

  /// True when joint `j`'s position channels are absolute translations (they replace the
  /// OFFSET, as on every Bandai Namco joint) rather than added to it (CMU root); decided from
  /// whether their mean over the frames sits near the OFFSET.
  bool positions_absolute(int j) const { return absolute_.at(j); }

  /// Forward kinematics of frame `i`: global transforms T_F_joint per joint, translations in
  /// metres (file units times `unit_scale`). `out` is resized to joint_count().
  void forward_kinematics(int i, double unit_scale, std::vector<Eigen::Isometry3d>& out) const;
  /// The local transforms T_parent_joint of frame `i` (T_F_joint for a root), translations in
  /// metres. Joints are stored parents first, so composing them in order is the FK above.
  void local_transforms(int i, double unit_scale, std::vector<Eigen::Isometry3d>& out) const;

  /// The BVH text of this motion (for tests and for saving procedural motions).
  std::string to_text() const;

 private:
  std::vector<BvhJoint> joints_;
  int channel_count_ = 0;
  double frame_time_ = 1.0 / 30.0;
  std::vector<std::vector<double>> frames_;
  std::string source_;
  std::vector<bool> absolute_;  ///< per joint: position channels replace the OFFSET
};

/// Parses BVH text. Throws std::runtime_error naming `source`, the line and what was expected.
Bvh parse_bvh(const std::string& text, const std::string& source);
/// Reads a .bvh file; throws std::runtime_error naming the file when it is missing or bad.
Bvh load_bvh(const std::filesystem::path& file);

/// Parses a channel order string such as "Zrotation Xrotation Yrotation" (tests, procedural).
std::vector<BvhChannel> parse_channels(const std::string& names);

}  // namespace hmc::sim
