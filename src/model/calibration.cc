#include "model/calibration.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/config.h"
#include "core/files.h"

namespace hmc::model {
namespace {

constexpr double kMaxDistortion = 1000.0;

class RigReader {
 public:
  explicit RigReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::runtime_error(source_ + ": key '" + key + "' " + what);
  }

  std::vector<double> numbers(const YAML::Node& parent, const std::string& key,
                              const std::string& path, std::size_t min_n, std::size_t max_n) const {
    const YAML::Node n = parent[key];
    if (!n) fail(path, "is missing");
    if (!n.IsSequence() || n.size() < min_n || n.size() > max_n) {
      fail(path, min_n == max_n ? "must be a list of " + std::to_string(min_n) + " numbers"
                                : "must be a list of " + std::to_string(min_n) + " to " +
                                      std::to_string(max_n) + " numbers");
    }
    std::vector<double> v;
    for (const auto& e : n) {
      try {
        v.push_back(e.as<double>());
      } catch (const YAML::Exception&) {
        fail(path, "must hold numbers only");
      }
      if (!std::isfinite(v.back())) fail(path, "must hold finite numbers");
    }
    return v;
  }

  Eigen::Vector3d vector3(const YAML::Node& parent, const std::string& key,
                          const std::string& path) const {
    const auto v = numbers(parent, key, path, 3, 3);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  }

  int integer(const YAML::Node& parent, const std::string& key, const std::string& path) const {
    const YAML::Node n = parent[key];
    if (!n) fail(path, "is missing");
    try {
      const int v = n.as<int>();
      if (v <= 0) fail(path, "must be a positive integer");
      return v;
    } catch (const YAML::Exception&) {
      fail(path, "must be a positive integer");
    }
  }

  void only_keys(const YAML::Node& map, const std::string& path,
                 const std::vector<std::string>& allowed) const {
    if (!map.IsMap()) fail(path, "must be a map");
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(path.empty() ? k : path + "." + k,
             "is not a known key (misspelt?); allowed here: " + list);
      }
    }
  }

  CameraCalibration camera(const YAML::Node& root, const std::string& name) const {
    const YAML::Node n = root[name];
    if (!n) fail(name, "is missing (each camera needs width, height, K, D)");
    only_keys(n, name, {"width", "height", "K", "D", "source"});
    CameraCalibration c;
    c.width = integer(n, "width", name + ".width");
    c.height = integer(n, "height", name + ".height");
    const auto k = numbers(n, "K", name + ".K", 9, 9);
    for (int i = 0; i < 9; ++i) c.K(i / 3, i % 3) = k[i];
    if (c.K(0, 0) <= 0 || c.K(1, 1) <= 0 || c.K(2, 2) != 1.0) {
      fail(name + ".K", "must be [fx, 0, cx, 0, fy, cy, 0, 0, 1] with fx, fy > 0");
    }
    if (n["D"]) c.D = numbers(n, "D", name + ".D", 0, 14);
    // OpenCV's calibrations give coefficients of a few units; 1e30 would fold the whole image
    // onto a point without any other error.
    for (const double d : c.D) {
      if (std::abs(d) > kMaxDistortion) {
        fail(name + ".D", "holds " + std::to_string(d) + "; distortion coefficients beyond ±" +
                              std::to_string(static_cast<int>(kMaxDistortion)) +
                              " are not a lens (re-run hmc-calib)");
      }
    }
    return c;
  }

  Eigen::Isometry3d transform(const YAML::Node& parent, const std::string& key,
                              const std::string& path) const {
    const YAML::Node n = parent[key];
    if (!n) fail(path, "is missing");
    only_keys(n, path, {"R", "T"});
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = rotation(n, "R", path + ".R");
    T.translation() = vector3(n, "T", path + ".T");
    return T;
  }

  Eigen::Matrix3d rotation(const YAML::Node& parent, const std::string& key,
                           const std::string& path) const {
    const auto r = numbers(parent, key, path, 9, 9);
    Eigen::Matrix3d R;
    for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = r[i];
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0) {
      fail(path, "must be a rotation matrix (orthonormal, det +1), row-major");
    }
    return R;
  }

 private:
  std::string source_;
};

void emit_matrix(YAML::Emitter& out, const Eigen::Matrix3d& m) {
  out << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 9; ++i) out << m(i / 3, i % 3);
  out << YAML::EndSeq;
}

void emit_vector(YAML::Emitter& out, const Eigen::Vector3d& v) {
  out << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
}

void emit_camera(YAML::Emitter& out, const CameraCalibration& c) {
  out << YAML::BeginMap;
  out << YAML::Key << "width" << YAML::Value << c.width;
  out << YAML::Key << "height" << YAML::Value << c.height;
  out << YAML::Key << "K" << YAML::Value;
  emit_matrix(out, c.K);
  out << YAML::Key << "D" << YAML::Value << YAML::Flow << c.D;
  out << YAML::EndMap;
}

void emit_transform(YAML::Emitter& out, const Eigen::Isometry3d& T) {
  out << YAML::BeginMap << YAML::Key << "R" << YAML::Value;
  emit_matrix(out, T.linear());
  out << YAML::Key << "T" << YAML::Value;
  emit_vector(out, T.translation());
  out << YAML::EndMap;
}

}  // namespace

Eigen::Isometry3d PtuMount::T_W_cam(double pan_rad, double tilt_rad) const {
  Eigen::Isometry3d T_base_tilt = Eigen::Isometry3d::Identity();
  T_base_tilt.linear() = (Eigen::AngleAxisd(pan_rad, Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()))
                             .toRotationMatrix();
  return T_W_base * T_base_tilt * T_tilt_cam;
}

Eigen::Isometry3d StereoCalibration::T_left_right() const {
  Eigen::Isometry3d T_right_left = Eigen::Isometry3d::Identity();
  T_right_left.linear() = R;
  T_right_left.translation() = T;
  return T_right_left.inverse();
}

StereoCalibration parse_stereo_calibration(const std::string& yaml_text,
                                           const std::string& source) {
  YAML::Node root;
  try {
    root = config::parse_yaml(yaml_text, source);
  } catch (const config::ConfigError& e) {
    throw std::runtime_error(e.what());  // a recording's rig is input, not the user's config
  }
  const RigReader r(source);
  if (!root.IsMap()) throw std::runtime_error(source + ": a rig file must be a map of keys");
  r.only_keys(root, "", {"left", "right", "R", "T", "ptu", "floor", "sync", "name", "description"});
  StereoCalibration c;
  c.left = r.camera(root, "left");
  c.right = r.camera(root, "right");
  c.R = r.rotation(root, "R", "R");
  c.T = r.vector3(root, "T", "T");
  if (c.T.norm() < 1e-4) r.fail("T", "gives a zero baseline; a stereo rig needs |T| > 0");
  if (const YAML::Node ptu = root["ptu"]) {
    if (!ptu.IsMap()) r.fail("ptu", "must be a map");
    // Keys beside the mount (port, baud, ...) belong to the PTU driver; catch misspelt
    // transforms here since a missing mount silently changes W.
    for (auto it = ptu.begin(); it != ptu.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (k.rfind("T_", 0) == 0 && k != "T_W_base" && k != "T_tilt_C") {
        r.fail("ptu." + k, "is not a known transform; use T_W_base and T_tilt_C");
      }
    }
    if (ptu["T_W_base"] || ptu["T_tilt_C"]) {
      PtuMount m;
      m.T_W_base = r.transform(ptu, "T_W_base", "ptu.T_W_base");
      m.T_tilt_cam = r.transform(ptu, "T_tilt_C", "ptu.T_tilt_C");
      c.ptu = m;
    }
  }
  if (const YAML::Node floor = root["floor"]) {
    r.only_keys(floor, "floor", {"point", "up"});
    FloorPlane f;
    f.point_W = r.vector3(floor, "point", "floor.point");
    f.up_W = r.vector3(floor, "up", "floor.up");
    if (f.up_W.norm() < 1e-6) {
      r.fail("floor.up", "must be the floor's upward normal in W (e.g. [0, -1, 0]), not zero");
    }
    f.up_W.normalize();
    c.floor = f;
  }
  return c;
}

StereoCalibration load_stereo_calibration(const std::filesystem::path& file) {
  return parse_stereo_calibration(
      read_file(file, "rig calibration",
                "run hmc-calib to make one or pass the recording's rig.yaml"),
      file.string());
}

std::string format_stereo_calibration(const StereoCalibration& c) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap;
  out << YAML::Key << "left" << YAML::Value;
  emit_camera(out, c.left);
  out << YAML::Key << "right" << YAML::Value;
  emit_camera(out, c.right);
  out << YAML::Key << "R" << YAML::Value;
  emit_matrix(out, c.R);
  out << YAML::Key << "T" << YAML::Value;
  emit_vector(out, c.T);
  if (c.ptu) {
    out << YAML::Key << "ptu" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "T_W_base" << YAML::Value;
    emit_transform(out, c.ptu->T_W_base);
    out << YAML::Key << "T_tilt_C" << YAML::Value;
    emit_transform(out, c.ptu->T_tilt_cam);
    out << YAML::EndMap;
  }
  if (c.floor) {
    out << YAML::Key << "floor" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "point" << YAML::Value;
    emit_vector(out, c.floor->point_W);
    out << YAML::Key << "up" << YAML::Value;
    emit_vector(out, c.floor->up_W);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void save_stereo_calibration(const StereoCalibration& calib, const std::filesystem::path& file) {
  std::ofstream out(file);
  if (!out) throw std::runtime_error(file.string() + ": cannot write rig calibration");
  out << format_stereo_calibration(calib);
  if (!out) throw std::runtime_error(file.string() + ": write failed (disk full?)");
}

StereoCalibration central_crop(StereoCalibration calib, int width, int height) {
  for (CameraCalibration* camera : {&calib.left, &calib.right}) {
    if (width <= 0 || height <= 0 || width > camera->width || height > camera->height) {
      throw std::invalid_argument("cannot crop a " + std::to_string(camera->width) + "x" +
                                  std::to_string(camera->height) + " camera to " +
                                  std::to_string(width) + "x" + std::to_string(height));
    }
    camera->K(0, 2) -= 0.5 * (camera->width - width);
    camera->K(1, 2) -= 0.5 * (camera->height - height);
    camera->width = width;
    camera->height = height;
  }
  return calib;
}

StereoCalibration default_stereo_calibration() {
  StereoCalibration c;
  CameraCalibration cam;
  cam.width = 640;
  cam.height = 480;
  // 60 degree horizontal field: fx = 320 / tan(30 deg).
  const double f = 320.0 / std::tan(30.0 * M_PI / 180.0);
  cam.K << f, 0.0, 319.5, 0.0, f, 239.5, 0.0, 0.0, 1.0;
  cam.D = {-0.12, 0.05, 0.0, 0.0, 0.0};
  c.left = cam;
  c.right = cam;
  c.right.K(0, 2) = 321.0;
  c.right.K(1, 2) = 238.8;
  c.right.D = {-0.11, 0.045, 0.0, 0.0, 0.0};
  // A slight rotation between the cameras, as a real head has; rectification removes it.
  c.R = Eigen::AngleAxisd(0.004, Eigen::Vector3d::UnitY()).toRotationMatrix() *
        Eigen::AngleAxisd(-0.002, Eigen::Vector3d::UnitX()).toRotationMatrix();
  c.T = Eigen::Vector3d(-0.12, 0.0005, 0.001);
  return c;
}

}  // namespace hmc::model
