#include "sim/render/scene.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace hmc::sim {
namespace {

Eigen::Vector3d to_W(const Eigen::Vector3d& origin_W, const std::array<double, 3>& s) {
  return origin_W + Eigen::Vector3d(s[0], -s[1], s[2]);
}

}  // namespace

Scene::Scene(const SceneConfig& config, const std::string& name,
             const Eigen::Vector3d& stage_origin_W)
    : config_(config), name_(name) {
  const auto& d = config.light.direction;
  light_dir_W_ = Eigen::Vector3d(d[0], -d[1], d[2]);
  if (light_dir_W_.norm() < 1e-6) {
    throw std::invalid_argument("scene '" + name + "': light.direction must not be zero");
  }
  light_dir_W_.normalize();

  SceneQuad floor;
  floor.centre_W = stage_origin_W;
  floor.half_u_W = Eigen::Vector3d::UnitX();
  floor.half_v_W = Eigen::Vector3d::UnitZ();
  floor.infinite = true;
  floor.surface = add_surface(config.floor, "floor");
  quads_.push_back(floor);
  if (config.ceiling_height_m > 0) {
    SceneQuad ceiling = floor;
    ceiling.centre_W.y() -= config.ceiling_height_m;
    ceiling.surface = add_surface(config.ceiling, "ceiling");
    quads_.push_back(ceiling);
  }
  for (const auto& o : config.objects) {
    const std::string what = o.name.empty() ? "an object" : "object '" + o.name + "'";
    const int surface = add_surface(o.surface, what);
    const Eigen::Vector3d centre = to_W(stage_origin_W, o.centre);
    // Front faces the camera (-z in W) at yaw 0; right is +x.
    const Eigen::Vector3d right(std::cos(o.yaw_rad), 0.0, std::sin(o.yaw_rad));
    const Eigen::Vector3d front(std::sin(o.yaw_rad), 0.0, -std::cos(o.yaw_rad));
    const Eigen::Vector3d up(0.0, -1.0, 0.0);
    const double hw = 0.5 * o.size[0], hh = 0.5 * o.size[1], hd = 0.5 * o.size[2];
    auto add = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
      SceneQuad q;
      q.centre_W = c;
      q.half_u_W = u;
      q.half_v_W = v;
      q.surface = surface;
      quads_.push_back(q);
    };
    if (o.kind == SceneObjectKind::kQuad) {
      add(centre, hw * right, hh * up);
      continue;
    }
    add(centre + hd * front, hw * right, hh * up);   // front
    add(centre - hd * front, -hw * right, hh * up);  // back
    add(centre + hw * right, -hd * front, hh * up);  // right side
    add(centre - hw * right, hd * front, hh * up);   // left side
    add(centre + hh * up, hw * right, -hd * front);  // top
    add(centre - hh * up, hw * right, hd * front);   // bottom
  }
}

int Scene::add_surface(const SurfaceConfig& surface, const std::string& what) {
  SceneSurface s;
  s.config = surface;
  if (surface.pattern == SurfacePattern::kPhoto) {
    if (surface.photo.empty()) {
      throw std::runtime_error("scene '" + name_ + "': " + what +
                               " has pattern photo but no photo file");
    }
    std::filesystem::path file(surface.photo);
    if (file.is_relative()) file = std::filesystem::path(config_.photo_dir) / file;
    s.photo = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (s.photo.empty()) {
      throw std::runtime_error("scene '" + name_ + "': cannot read the photo " + file.string() +
                               " of " + what +
                               " (install Debian's opencv-doc, see tools/install-deps.sh, or set "
                               "photo_dir)");
    }
  }
  surfaces_.push_back(std::move(s));
  return static_cast<int>(surfaces_.size()) - 1;
}

std::vector<std::string> scene_names(const std::filesystem::path& config_dir) {
  std::vector<std::string> names;
  const std::filesystem::path dir = config_dir / "scenes";
  if (std::filesystem::is_directory(dir)) {
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

SceneConfig load_scene_config(const std::filesystem::path& config_dir, const std::string& name,
                              const std::vector<std::string>& sets) {
  const std::vector<std::string> names = scene_names(config_dir);
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw config::ConfigError("unknown scene '" + name + "'; scenes there are (in " +
                              (config_dir / "scenes").string() +
                              "): " + (list.empty() ? "none" : list));
  }
  return config::load<SceneConfig>(config_dir / "scenes" / (name + ".yaml"), sets);
}

}  // namespace hmc::sim
