#include "sim/world/skeleton_map.h"

#include <algorithm>
#include <stdexcept>

namespace hmc::sim {

void JointRef::validate() const {
  if (joints.empty()) throw config::ConfigError("joints: list at least one BVH joint name");
}

void SkeletonMap::validate() const {
  if (name.empty()) throw config::ConfigError("name: must not be empty");
  if (detect.empty()) throw config::ConfigError("detect: list the joint names of the family");
  for (int i = 0; i < kPointCount; ++i) {
    if (points[i].joints.empty()) {
      throw config::ConfigError(std::string(kPointNames[i]) +
                                ": missing; every point needs a joint reference");
    }
  }
}

ResolvedMap::ResolvedMap(const SkeletonMap& map, const Bvh& bvh) : map_(map) {
  for (int i = 0; i < kPointCount; ++i) {
    const JointRef& r = map.points[i];
    for (const auto& name : r.joints) {
      const int j = bvh.find(name);
      if (j < 0) {
        throw std::runtime_error("skeleton map '" + map.name + "': point '" + kPointNames[i] +
                                 "' needs joint '" + name + "', which " + bvh.source() +
                                 " does not have; pick another map with --skeleton");
      }
      refs_[i].joints.push_back(j);
    }
    refs_[i].offset = Eigen::Vector3d(r.offset[0], r.offset[1], r.offset[2]);
  }
}

void ResolvedMap::evaluate(const std::vector<Eigen::Isometry3d>& T_F_joint,
                           std::array<Eigen::Vector3d, kPointCount>& out) const {
  for (int i = 0; i < kPointCount; ++i) {
    const Ref& r = refs_[i];
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int j : r.joints) p += T_F_joint[j].translation();
    p /= static_cast<double>(r.joints.size());
    out[i] = p + T_F_joint[r.joints.front()].linear() * r.offset;
  }
}

SkeletonMap load_skeleton_map(const std::filesystem::path& file) {
  return config::load<SkeletonMap>(file);
}

std::vector<SkeletonMap> load_skeleton_maps(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  if (std::filesystem::is_directory(dir)) {
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      if (e.path().extension() == ".yaml") files.push_back(e.path());
    }
  }
  if (files.empty()) {
    throw std::runtime_error(dir.string() +
                             ": no skeleton maps (*.yaml); point --config-dir at the repo's "
                             "config/ folder");
  }
  std::sort(files.begin(), files.end());
  std::vector<SkeletonMap> maps;
  for (const auto& f : files) maps.push_back(load_skeleton_map(f));
  return maps;
}

const SkeletonMap& pick_skeleton_map(const Bvh& bvh, const std::vector<SkeletonMap>& maps) {
  const SkeletonMap* best = nullptr;
  for (const auto& m : maps) {
    const bool all = std::all_of(m.detect.begin(), m.detect.end(),
                                 [&](const std::string& n) { return bvh.find(n) >= 0; });
    if (all && (!best || m.detect.size() > best->detect.size())) best = &m;
  }
  if (best) return *best;
  std::string tried, names;
  for (const auto& m : maps) tried += (tried.empty() ? "" : ", ") + m.name;
  for (int i = 0; i < std::min(bvh.joint_count(), 8); ++i) {
    names += (i ? ", " : "") + bvh.joints()[i].name;
  }
  throw std::runtime_error(bvh.source() + ": no skeleton map matches its joint names (" + names +
                           ", ...); tried " + tried +
                           ". Add a map to config/skeletons/ or name one with --skeleton");
}

const SkeletonMap& find_skeleton_map(const std::string& name,
                                     const std::vector<SkeletonMap>& maps) {
  std::string names;
  for (const auto& m : maps) {
    if (m.name == name) return m;
    names += (names.empty() ? "" : ", ") + m.name;
  }
  throw std::runtime_error("no skeleton map named '" + name + "'; there are: " + names);
}

}  // namespace hmc::sim
