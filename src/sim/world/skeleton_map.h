// Joint maps from a BVH skeleton family to the scored joints (DESIGN.md "Outputs") and to the
// anchor points the rendered person is built from. Kept in config/skeletons/*.yaml; the map
// is picked from the joint names a file has (never from its file name) or named explicitly.
// Units: metres; offsets are in the local frame of the first listed BVH joint.
// Thread-safety: plain values; ResolvedMap is immutable and its methods are reentrant.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"
#include "model/body_model.h"
#include "sim/world/bvh.h"

namespace hmc::sim {

/// A point rigidly attached to the skeleton: the mean of the listed joints' positions plus an
/// offset in the first joint's local frame.
struct JointRef {
  /// BVH joint names whose global positions are averaged (at least one).
  std::vector<std::string> joints;
  /// Added in the local frame of joints[0] after averaging, m.
  std::array<double, 3> offset{0.0, 0.0, 0.0};

  template <typename Archive>
  void serialize(Archive& a) {
    a("joints", joints);
    a("offset", offset, config::Range{-1.0, 1.0});
  }
  void validate() const;
};

/// Every point the world uses, scored joints first (in model::Joint order).
enum Point : int {
  kPHead = 0,
  kPShoulderL,
  kPElbowL,
  kPWristL,
  kPShoulderR,
  kPElbowR,
  kPWristR,
  kPTorso,
  kPWaist,
  kPChest,
  kPNeck,
  kPHeadBase,
  kPHeadTop,
  kPNose,
  kPClavicleL,
  kPClavicleR,
  kPHandTipL,
  kPHandTipR,
  kPThumbL,
  kPThumbR,
  kPHipL,
  kPHipR,
  kPKneeL,
  kPKneeR,
  kPAnkleL,
  kPAnkleR,
  kPToeL,
  kPToeR,
  kPointCount
};
inline constexpr std::array<const char*, kPointCount> kPointNames{
    "head",       "shoulder_l", "elbow_l",    "wrist_l",    "shoulder_r", "elbow_r",  "wrist_r",
    "torso",      "waist",      "chest",      "neck",       "head_base",  "head_top", "nose",
    "clavicle_l", "clavicle_r", "hand_tip_l", "hand_tip_r", "thumb_l",    "thumb_r",  "hip_l",
    "hip_r",      "knee_l",     "knee_r",     "ankle_l",    "ankle_r",    "toe_l",    "toe_r"};
static_assert(static_cast<int>(kPTorso) + 1 == model::kJointCount,
              "scored joints come first, in model::Joint order");

struct SkeletonMap {
  /// Name used with --skeleton, e.g. "bandai_namco".
  std::string name;
  /// Human-readable origin of the family.
  std::string description;
  /// File units to metres (0.01 for centimetres), m/unit.
  double unit_scale = 0.01;
  /// Frames dropped from the start (CMU/iClone files begin with a T-pose), frames.
  int skip_leading_frames = 0;
  /// Joint names that identify the family; a file matches when it has all of them.
  std::vector<std::string> detect;
  /// One reference per Point, in kPointNames order (keys are the point names).
  std::array<JointRef, kPointCount> points;

  template <typename Archive>
  void serialize(Archive& a) {
    a("name", name);
    a("description", description);
    a("unit_scale", unit_scale, config::Range{1e-4, 10.0});
    a("skip_leading_frames", skip_leading_frames, config::Range{0, 1000});
    a("detect", detect);
    for (int i = 0; i < kPointCount; ++i) a(kPointNames[i], points[i]);
  }
  void validate() const;
};

/// A map bound to one file's joint indices.
class ResolvedMap {
 public:
  /// Throws std::runtime_error naming the map, the file and the missing joint.
  ResolvedMap(const SkeletonMap& map, const Bvh& bvh);
  /// Points in the BVH frame F, m, from global joint transforms (translations in m).
  void evaluate(const std::vector<Eigen::Isometry3d>& T_F_joint,
                std::array<Eigen::Vector3d, kPointCount>& out) const;
  const SkeletonMap& map() const { return map_; }

 private:
  struct Ref {
    std::vector<int> joints;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  };
  SkeletonMap map_;
  std::array<Ref, kPointCount> refs_;
};

/// Loads one map file strictly.
SkeletonMap load_skeleton_map(const std::filesystem::path& file);
/// Loads every *.yaml in `dir`, sorted by file name. Throws when there is none.
std::vector<SkeletonMap> load_skeleton_maps(const std::filesystem::path& dir);
/// The map whose `detect` joints the file all has (the most specific one when several do).
/// Throws listing the maps tried and the file's first joint names when none matches.
const SkeletonMap& pick_skeleton_map(const Bvh& bvh, const std::vector<SkeletonMap>& maps);
/// The map called `name`; throws listing the names there are.
const SkeletonMap& find_skeleton_map(const std::string& name, const std::vector<SkeletonMap>& maps);

}  // namespace hmc::sim
