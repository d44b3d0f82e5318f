#include "sim/synth/synthetic_world.h"

#include <fstream>
#include <stdexcept>

#include "sim/world/procedural.h"

namespace hmc::sim {
namespace {

constexpr std::string_view kProceduralPrefix = "procedural:";

}  // namespace

void WorldConfig::validate() const {
  if (motion.empty()) {
    std::string names;
    for (const std::string& n : procedural_motion_names()) names += (names.empty() ? "" : ", ") + n;
    throw config::ConfigError("motion: is empty; give \"procedural:NAME\" (" + names +
                              ") or the path of a BVH file");
  }
  render.validate();
}

WorldConfig load_world(const std::filesystem::path& recording) {
  return config::load<WorldConfig>(recording / kWorldFileName);
}

void write_world(const std::filesystem::path& recording, const WorldConfig& world) {
  const std::filesystem::path file = recording / kWorldFileName;
  std::ofstream out(file);
  out << "# The synthetic world this recording was rendered from (sim/synth/synthetic_world.h);\n"
         "# hmc-fake-rig --ptu renders it again at the simulated head's angles.\n"
      << config::dump(world) << "\n";
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

SyntheticWorld::SyntheticWorld(const WorldConfig& config,
                               const model::StereoCalibration& calibration,
                               const std::filesystem::path& skeletons_dir)
    : config_(config) {
  config_.validate();
  const bool procedural = config_.motion.rfind(kProceduralPrefix, 0) == 0;
  motion_ = std::make_unique<Motion>(open_motion(
      procedural ? config_.motion.substr(kProceduralPrefix.size()) : config_.motion, skeletons_dir,
      config_.placement, config_.skeleton_map, config_.procedural_duration_s));
  config_.skeleton_map = motion_->map_name();
  const Eigen::Vector3d stage = stage_origin(
      config_.placement.lateral_m, config_.placement.distance_m, config_.placement.camera_height_m);
  auto scene = std::make_shared<const Scene>(config_.scene, config_.scene_name, stage);
  renderer_ = std::make_unique<StereoRenderer>(calibration, config_.render, config_.subject,
                                               std::move(scene), config_.seed);
}

SyntheticWorld::~SyntheticWorld() = default;

void SyntheticWorld::render(uint64_t frame, double t_s, double pan_rad, double tilt_rad,
                            StereoImages& out) {
  const PoseAt pose_at = [this](double t, PointSet& points) {
    motion_->sample(t, frame_);
    points = frame_.points;
  };
  renderer_->render(frame, t_s, pan_rad, tilt_rad, pose_at, out);
}

}  // namespace hmc::sim
