// The room the person stands in: a floor, optional ceiling, and vertical quads and boxes
// (walls, posters, furniture, a table) coloured by real photographs or procedural patterns.
// One YAML file per scene in config/scenes/ (plain.yaml, cluttered.yaml, table.yaml).
//
// Scene objects are placed in the stage frame S: origin on the floor below the person's mean
// pelvis position, x right (as W), y up, z away from the camera; metres. So a wall "1.5 m
// behind the person" stays behind them at any --distance. Colours are BGR 0..255.
// Thread-safety: Scene is immutable after construction.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/config.h"

namespace hmc::sim {

/// bricks: running-bond bricks of bgr in mortar of accent_bgr, period_m long; noise:
/// multi-octave value noise between bgr and accent_bgr at scale period_m (a high-texture wall).
enum class SurfacePattern { kPlain, kWood, kStripes, kChecks, kPhoto, kBricks, kNoise };
inline constexpr std::array<config::EnumName<SurfacePattern>, 7> kSurfacePatternNames{
    {{"plain", SurfacePattern::kPlain},
     {"wood", SurfacePattern::kWood},
     {"stripes", SurfacePattern::kStripes},
     {"checks", SurfacePattern::kChecks},
     {"photo", SurfacePattern::kPhoto},
     {"bricks", SurfacePattern::kBricks},
     {"noise", SurfacePattern::kNoise}}};

enum class SceneObjectKind { kQuad, kBox };
inline constexpr std::array<config::EnumName<SceneObjectKind>, 2> kSceneObjectKindNames{
    {{"quad", SceneObjectKind::kQuad}, {"box", SceneObjectKind::kBox}}};

/// How a surface looks.
struct SurfaceConfig {
  SurfacePattern pattern = SurfacePattern::kPlain;
  /// Main colour (multiplies a photo), BGR 0..255.
  std::array<double, 3> bgr{200.0, 200.0, 200.0};
  /// Second colour of wood grain, stripes, checks and noise, and the mortar of bricks, BGR
  /// 0..255.
  std::array<double, 3> accent_bgr{120.0, 120.0, 120.0};
  /// Period of stripes, checks and wood grain, a brick's length, the noise's coarsest scale, m.
  double period_m = 0.2;
  /// Photo file for pattern photo, relative to SceneConfig::photo_dir (or absolute).
  std::string photo;
  /// Marks a skin-coloured distractor (label kSkinLikeObject in the label image).
  bool skin_like = false;

  template <typename Archive>
  void serialize(Archive& a) {
    a("pattern", pattern, kSurfacePatternNames);
    a("bgr", bgr, config::Range{0.0, 255.0});
    a("accent_bgr", accent_bgr, config::Range{0.0, 255.0});
    a("period_m", period_m, config::Range{0.005, 10.0});
    a("photo", photo);
    a("skin_like", skin_like);
  }
};

struct SceneObjectConfig {
  /// Free text for messages.
  std::string name;
  SceneObjectKind kind = SceneObjectKind::kQuad;
  /// Centre in the stage frame S (x right, y up from the floor, z away from the camera), m.
  std::array<double, 3> centre{0.0, 1.0, 1.5};
  /// Width (x), height (y), depth (z; ignored for a quad), m.
  std::array<double, 3> size{1.0, 1.0, 0.0};
  /// Turn about the vertical; positive turns the object's front towards +x, rad.
  double yaw_rad = 0.0;
  SurfaceConfig surface;

  template <typename Archive>
  void serialize(Archive& a) {
    a("name", name);
    a("kind", kind, kSceneObjectKindNames);
    a("centre", centre, config::Range{-50.0, 50.0});
    a("size", size, config::Range{0.0, 50.0});
    a("yaw_rad", yaw_rad, config::Range{-6.3, 6.3});
    a("surface", surface);
  }
};

struct LightConfig {
  /// Direction the light travels, in S (y up); normalised on use.
  std::array<double, 3> direction{0.4, -0.8, 0.5};
  /// Ambient share of the light, unitless.
  double ambient = 0.55;
  /// Directional share of the light, unitless.
  double diffuse = 0.55;

  template <typename Archive>
  void serialize(Archive& a) {
    a("direction", direction, config::Range{-1.0, 1.0});
    a("ambient", ambient, config::Range{0.0, 2.0});
    a("diffuse", diffuse, config::Range{0.0, 2.0});
  }
};

struct SceneConfig {
  /// Free text for meta.yaml.
  std::string description;
  /// Where photo textures are looked up (Debian opencv-doc's example data), path.
  std::string photo_dir = "/usr/share/doc/opencv-doc/examples/data";
  /// Colour where a ray hits nothing, BGR 0..255.
  std::array<double, 3> void_bgr{180.0, 180.0, 185.0};
  SurfaceConfig floor;
  /// Ceiling height above the floor; 0 for none, m.
  double ceiling_height_m = 0.0;
  SurfaceConfig ceiling;
  LightConfig light;
  std::vector<SceneObjectConfig> objects;

  template <typename Archive>
  void serialize(Archive& a) {
    a("description", description);
    a("photo_dir", photo_dir);
    a("void_bgr", void_bgr, config::Range{0.0, 255.0});
    a("floor", floor);
    a("ceiling_height_m", ceiling_height_m, config::Range{0.0, 10.0});
    a("ceiling", ceiling);
    a("light", light);
    a("objects", objects);
  }
};

/// One textured rectangle in W: centre + s * half_u + r * half_v for s, r in [-1, 1].
struct SceneQuad {
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_u_W = Eigen::Vector3d::UnitX();  ///< to the texture's right, m
  Eigen::Vector3d half_v_W = Eigen::Vector3d::UnitY();  ///< to the texture's top, m
  int surface = 0;                                      ///< index into Scene::surfaces()
  bool infinite = false;  ///< a floor or ceiling plane: no bounds, texture in metres
};

/// A surface with its photo decoded.
struct SceneSurface {
  SurfaceConfig config;
  cv::Mat photo;  ///< CV_8UC3, empty unless pattern is photo
};

class Scene {
 public:
  /// Builds the scene's quads in W. `stage_origin_W` is the origin of the stage frame S in W
  /// (see the file comment); S's axes are W's with y flipped. Throws std::runtime_error naming
  /// the scene, object and path when a photo cannot be read (install opencv-doc, or set
  /// photo_dir).
  Scene(const SceneConfig& config, const std::string& name, const Eigen::Vector3d& stage_origin_W);

  const std::string& name() const { return name_; }
  const SceneConfig& config() const { return config_; }
  const std::vector<SceneQuad>& quads() const { return quads_; }
  const std::vector<SceneSurface>& surfaces() const { return surfaces_; }
  /// Direction the light travels, W, unit.
  const Eigen::Vector3d& light_dir_W() const { return light_dir_W_; }

 private:
  int add_surface(const SurfaceConfig& surface, const std::string& what);

  SceneConfig config_;
  std::string name_;
  std::vector<SceneQuad> quads_;
  std::vector<SceneSurface> surfaces_;
  Eigen::Vector3d light_dir_W_ = Eigen::Vector3d::UnitY();
};

/// The scene names there are: the *.yaml stems in `config_dir`/scenes/, sorted.
std::vector<std::string> scene_names(const std::filesystem::path& config_dir);

/// Loads scene `name` strictly from `config_dir`/scenes/<name>.yaml (then --set overrides).
/// Throws config::ConfigError listing the scenes there are for an unknown name.
SceneConfig load_scene_config(const std::filesystem::path& config_dir, const std::string& name,
                              const std::vector<std::string>& sets = {});

/// The stage origin in W for a person whose mean pelvis is at (lateral_m, -, distance_m) in W,
/// with the floor camera_height_m below the camera (W's y points down).
inline Eigen::Vector3d stage_origin(double lateral_m, double distance_m, double camera_height_m) {
  return {lateral_m, camera_height_m, distance_m};
}

}  // namespace hmc::sim
