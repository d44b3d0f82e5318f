// The synthetic world of a recording, complete: the motion, its placement, the subject, the
// scene, the render settings and the seed. hmc-synth renders a recording from it and writes it
// as the recording's world.yaml; hmc-fake-rig --ptu loads that file and renders the same world
// again on the fly from whatever angles the simulated pan-tilt unit has reached, so a head that
// turns sees what a real one would (the rest of the room, the person from the new viewpoint).
// Rendering frame i at the recorded angles with the recorded cameras gives the recording's own
// frame i, bit for bit (the noise depends only on seed, frame and camera). Bystanders are
// other people in the room: drawn in both images, never in the truth.
// Frames and units as in sim/world/motion.h and sim/render/renderer.h: W, metres, radians, s.
// Thread-safety: SyntheticWorld is thread-compatible (one thread renders at a time); truth()
// is const and reentrant.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "model/calibration.h"
#include "sim/render/renderer.h"
#include "sim/render/scene.h"
#include "sim/render/subject.h"
#include "sim/world/motion.h"

namespace hmc::sim {

/// What a random world drew (sim/synth/random_world.h), for the benchmark's breakdown by
/// factor; left empty for worlds made by hand.
struct WorldTags {
  /// Fitzpatrick phototype of the person's skin, 1..6 (0: not drawn).
  int skin_type = 0;
  /// The wall behind the person: photo, plain, high_texture or skin_like (empty: not drawn).
  std::string room;
  /// What hides part of the person: none, table, chair or held_object.
  std::string occlusion;
  /// A second person in view: none, standing or walking.
  std::string bystander;
  /// adult or child.
  std::string person;

  template <typename Archive>
  void serialize(Archive& a) {
    a("skin_type", skin_type, config::Range{0, 6});
    a("room", room);
    a("occlusion", occlusion);
    a("bystander", bystander);
    a("person", person);
  }
};

/// Another person in the room.
struct BystanderConfig {
  /// What moves: "procedural:NAME" (sim/world/procedural.h) or the path of a BVH file.
  std::string motion;
  /// Skeleton map (config/skeletons/NAME.yaml); empty picks one from the BVH joint names.
  std::string skeleton_map;
  /// Length of a procedural motion, s.
  double procedural_duration_s = 20.0;
  /// Where they stand and how they are sized; camera_height_m is the world's (one floor for
  /// everybody), and subject_height_m 0 takes subject.height_m.
  PlacementConfig placement;
  SubjectConfig subject;

  template <typename Archive>
  void serialize(Archive& a) {
    a("motion", motion);
    a("skeleton_map", skeleton_map);
    a("procedural_duration_s", procedural_duration_s, config::Range{0.5, 3600.0});
    a("placement", placement);
    a("subject", subject);
  }
  void validate() const;
};

struct WorldConfig {
  /// What moves: "procedural:NAME" (sim/world/procedural.h) or the path of a BVH file.
  std::string motion;
  /// Length of a procedural motion, s.
  double procedural_duration_s = 20.0;
  /// Skeleton map (config/skeletons/NAME.yaml); empty picks one from the BVH joint names.
  std::string skeleton_map;
  /// Seed of the camera noise and drifts.
  uint64_t seed = 1;
  PlacementConfig placement;
  RenderConfig render;
  /// The subject's profile number (config/subjects/subjectN.yaml) and the profile itself.
  int subject_id = 1;
  SubjectConfig subject;
  /// Other people in the room, drawn in both images but not in the truth.
  std::vector<BystanderConfig> bystanders;
  /// The scene's name (config/scenes/NAME.yaml) and the scene itself.
  std::string scene_name = "plain";
  SceneConfig scene;
  WorldTags tags;

  template <typename Archive>
  void serialize(Archive& a) {
    a("motion", motion);
    a("procedural_duration_s", procedural_duration_s, config::Range{0.5, 3600.0});
    a("skeleton_map", skeleton_map);
    a("seed", seed);
    a("placement", placement);
    a("render", render);
    a("subject_id", subject_id, config::Range{1, 1000});
    a("subject", subject);
    a("bystanders", bystanders);
    a("scene_name", scene_name);
    a("scene", scene);
    a("tags", tags);
  }
  void validate() const;
};

/// The file name of the world inside a recording directory.
inline constexpr const char* kWorldFileName = "world.yaml";

/// Loads `recording`/world.yaml strictly; throws config::ConfigError naming the file and key.
/// Opens a world's motion: "procedural:NAME" (procedural_duration_s long) or a BVH file,
/// placed by `placement` (see open_motion). Throws as open_motion does.
Motion open_world_motion(const std::string& motion, const std::filesystem::path& skeletons_dir,
                         const PlacementConfig& placement, const std::string& skeleton_map,
                         double procedural_duration_s);

WorldConfig load_world(const std::filesystem::path& recording);
/// Writes `world` as `recording`/world.yaml; throws std::runtime_error if it cannot.
void write_world(const std::filesystem::path& recording, const WorldConfig& world);

class SyntheticWorld {
 public:
  /// Builds the motion (skeleton maps from `skeletons_dir`), the scene and a renderer for the
  /// cameras of `calibration` (which may differ from the recording's: a crop, another lens).
  /// Throws std::runtime_error naming what cannot be read (BVH file, skeleton map, photo) and
  /// config::ConfigError for an invalid config.
  SyntheticWorld(const WorldConfig& config, const model::StereoCalibration& calibration,
                 const std::filesystem::path& skeletons_dir);
  ~SyntheticWorld();
  SyntheticWorld(const SyntheticWorld&) = delete;
  SyntheticWorld& operator=(const SyntheticWorld&) = delete;

  /// Renders frame `frame` at `t_s` with the head at (`pan_rad`, `tilt_rad`) into `out`.
  void render(uint64_t frame, double t_s, double pan_rad, double tilt_rad, StereoImages& out);
  /// The skeleton map's points at `t_s` (scored joints first), W, m. `scratch` is reused.
  void points(double t_s, MotionFrame& scratch) const { motion_->sample(t_s, scratch); }

  const Motion& motion() const { return *motion_; }
  const StereoRenderer& renderer() const { return *renderer_; }
  const WorldConfig& config() const { return config_; }

 private:
  WorldConfig config_;
  std::unique_ptr<Motion> motion_;
  /// The bystanders' motions and scratch frames; declared before renderer_, whose ExtraBody
  /// pose_at uses them, so they outlive it.
  std::vector<std::unique_ptr<Motion>> bystander_motions_;
  std::vector<MotionFrame> bystander_frames_;
  std::unique_ptr<StereoRenderer> renderer_;
  MotionFrame frame_;  ///< render()'s scratch for the exposure samples
};

}  // namespace hmc::sim
