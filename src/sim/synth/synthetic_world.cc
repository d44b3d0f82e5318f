#include "sim/synth/synthetic_world.h"

#include <fstream>
#include <stdexcept>

#include "sim/world/procedural.h"

namespace hmc::sim {
namespace {

constexpr std::string_view kProceduralPrefix = "procedural:";

void check_motion(const std::string& motion, const std::string& key) {
  if (!motion.empty()) return;
  std::string names;
  for (const std::string& n : procedural_motion_names()) names += (names.empty() ? "" : ", ") + n;
  throw config::ConfigError(key + ": is empty; give \"procedural:NAME\" (" + names +
                            ") or the path of a BVH file");
}

}  // namespace

Motion open_world_motion(const std::string& motion, const std::filesystem::path& skeletons_dir,
                         const PlacementConfig& placement, const std::string& skeleton_map,
                         double procedural_duration_s) {
  const bool procedural = motion.rfind(kProceduralPrefix, 0) == 0;
  return open_motion(procedural ? motion.substr(kProceduralPrefix.size()) : motion, skeletons_dir,
                     placement, skeleton_map, procedural_duration_s);
}

void BystanderConfig::validate() const { check_motion(motion, "motion"); }

void WorldConfig::validate() const {
  check_motion(motion, "motion");
  for (std::size_t i = 0; i < bystanders.size(); ++i) {
    check_motion(bystanders[i].motion, "bystanders[" + std::to_string(i) + "].motion");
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
  motion_ = std::make_unique<Motion>(open_world_motion(config_.motion, skeletons_dir,
                                                       config_.placement, config_.skeleton_map,
                                                       config_.procedural_duration_s));
  config_.skeleton_map = motion_->map_name();
  std::vector<ExtraBody> extra_bodies;
  bystander_frames_.resize(config_.bystanders.size());
  for (std::size_t i = 0; i < config_.bystanders.size(); ++i) {
    BystanderConfig& b = config_.bystanders[i];
    PlacementConfig placement = b.placement;
    placement.camera_height_m = config_.placement.camera_height_m;
    if (placement.subject_height_m == 0) placement.subject_height_m = b.subject.height_m;
    try {
      bystander_motions_.push_back(std::make_unique<Motion>(open_world_motion(
          b.motion, skeletons_dir, placement, b.skeleton_map, b.procedural_duration_s)));
    } catch (const std::exception& e) {
      throw std::runtime_error("bystanders[" + std::to_string(i) + "]: " + e.what());
    }
    b.skeleton_map = bystander_motions_.back()->map_name();
    const Motion* motion = bystander_motions_.back().get();
    MotionFrame* frame = &bystander_frames_[i];
    extra_bodies.push_back({b.subject, [motion, frame](double t, PointSet& points) {
                              motion->sample(t, *frame);
                              points = frame->points;
                            }});
  }
  const Eigen::Vector3d stage = stage_origin(
      config_.placement.lateral_m, config_.placement.distance_m, config_.placement.camera_height_m);
  auto scene = std::make_shared<const Scene>(config_.scene, config_.scene_name, stage);
  renderer_ =
      std::make_unique<StereoRenderer>(calibration, config_.render, config_.subject,
                                       std::move(scene), config_.seed, std::move(extra_bodies));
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
