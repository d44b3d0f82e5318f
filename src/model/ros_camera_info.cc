#include "model/ros_camera_info.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <sstream>
#include <stdexcept>

#include "core/config.h"
#include "core/files.h"

namespace hmc::model {
namespace {

const std::vector<std::string> kTopKeys = {"image_width",          "image_height",
                                           "camera_name",          "camera_matrix",
                                           "distortion_model",     "distortion_coefficients",
                                           "rectification_matrix", "projection_matrix"};

/// Coefficients each distortion model takes (sensor_msgs/distortion_models.h). Fisheye
/// ("equidistant") is left out: rig.yaml's cameras use OpenCV's pinhole distortion.
std::size_t distortion_count(const std::string& model) {
  if (model == "plumb_bob") return 5;
  if (model == "rational_polynomial") return 8;
  return 0;
}

class InfoReader {
 public:
  explicit InfoReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::runtime_error(source_ + ": key '" + key + "' " + what);
  }

  YAML::Node need(const YAML::Node& root, const std::string& key) const {
    const YAML::Node n = root[key];
    if (!n) fail(key, "is missing (a ROS camera_info file needs " + key_list() + ")");
    return n;
  }

  int positive(const YAML::Node& root, const std::string& key) const {
    const YAML::Node n = need(root, key);
    try {
      const int v = n.as<int>();
      if (v > 0) return v;
    } catch (const YAML::Exception&) {
    }
    fail(key, "must be a positive integer");
  }

  std::string text(const YAML::Node& root, const std::string& key) const {
    const YAML::Node n = need(root, key);
    if (!n.IsScalar()) fail(key, "must be a string");
    return n.as<std::string>();
  }

  /// A {rows, cols, data} map; returns data row-major. `cols` 0 accepts any column count.
  std::vector<double> matrix(const YAML::Node& root, const std::string& key, int rows,
                             int cols) const {
    const YAML::Node n = need(root, key);
    if (!n.IsMap()) fail(key, "must be a map of rows, cols and data");
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (k != "rows" && k != "cols" && k != "data") {
        fail(key + "." + k, "is not a known key (misspelt?); allowed here: rows, cols, data");
      }
    }
    const int r = dimension(n, key, "rows");
    const int c = dimension(n, key, "cols");
    if (r != rows || c != cols) {
      fail(key, fmt::format("is {}x{} (rows x cols) but must be {}x{}", r, c, rows, cols));
    }
    const YAML::Node data = n["data"];
    if (!data) fail(key + ".data", "is missing");
    if (!data.IsSequence() || data.size() != static_cast<std::size_t>(rows * cols)) {
      fail(key + ".data", fmt::format("must be a list of rows x cols = {} numbers", rows * cols));
    }
    std::vector<double> v;
    for (const auto& e : data) {
      try {
        v.push_back(e.as<double>());
      } catch (const YAML::Exception&) {
        fail(key + ".data", "must hold numbers only");
      }
      if (!std::isfinite(v.back())) fail(key + ".data", "must hold finite numbers");
    }
    return v;
  }

  void only_known_keys(const YAML::Node& root) const {
    for (auto it = root.begin(); it != root.end(); ++it) {
      const std::string k = it->first.as<std::string>();
      if (std::find(kTopKeys.begin(), kTopKeys.end(), k) == kTopKeys.end()) {
        fail(k, "is not a key of a ROS camera_info file (misspelt?); allowed: " + key_list());
      }
    }
  }

 private:
  int dimension(const YAML::Node& n, const std::string& key, const std::string& which) const {
    const YAML::Node d = n[which];
    if (!d) fail(key + "." + which, "is missing");
    try {
      return d.as<int>();
    } catch (const YAML::Exception&) {
      fail(key + "." + which, "must be an integer");
    }
  }

  static std::string key_list() {
    std::string list;
    for (const auto& k : kTopKeys) list += (list.empty() ? "" : ", ") + k;
    return list;
  }

  std::string source_;
};

bool is_rotation(const Eigen::Matrix3d& R) {
  return (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-4 && R.determinant() > 0;
}

/// The rotation nearest `m`: ROS's files keep 8 decimals of R, so products of them drift off
/// orthonormal by ~1e-8, more than rig.yaml's readers should have to forgive.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

/// A number YAML 1.1 readers (PyYAML, used by ROS's Python tools) take as a float: the
/// shortest text that reads back to the same double, with a '.' before any exponent.
std::string number(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".n") != std::string::npos) return s;  // has a '.', or is inf / nan
  const auto e = s.find('e');
  return e == std::string::npos ? s + ".0" : s.insert(e, ".0");
}

std::string matrix_text(const std::string& key, int rows, int cols, const double* data) {
  std::string out = fmt::format("{}:\n  rows: {}\n  cols: {}\n  data: [", key, rows, cols);
  for (int r = 0; r < rows; ++r) {
    if (r) out += ",\n         ";
    for (int c = 0; c < cols; ++c) {
      if (c) out += ", ";
      out += number(data[r * cols + c]);
    }
  }
  return out + "]\n";
}

std::string name_of(const RosCameraInfo& info, const std::string& side) {
  return info.source.empty() ? "the " + side + " camera_info" : info.source;
}

cv::Mat to_cv(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> from_cv(const cv::Mat& m) {
  Eigen::Matrix<double, Rows, Cols> out;
  for (int r = 0; r < Rows; ++r) {
    for (int c = 0; c < Cols; ++c) out(r, c) = m.at<double>(r, c);
  }
  return out;
}

/// The rectified camera's offset from the stereo frame, P = K' [I | t]: t = K'^-1 P[:, 3], m.
Eigen::Vector3d rectified_offset(const RosCameraInfo& info) {
  return info.P.leftCols<3>().inverse() * info.P.col(3);
}

}  // namespace

RosCameraInfo parse_ros_camera_info(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = config::parse_yaml(yaml_text, source);
  } catch (const config::ConfigError& e) {
    throw std::runtime_error(e.what());
  }
  if (!root.IsMap()) {
    throw std::runtime_error(source + ": must be a map of camera_info keys (image_width, ...)");
  }
  InfoReader in(source);
  in.only_known_keys(root);
  RosCameraInfo info;
  info.source = source;
  info.width = in.positive(root, "image_width");
  info.height = in.positive(root, "image_height");
  // ROS's own reader calls a file without a name "unknown"; it is only a label here.
  info.camera_name = root["camera_name"] ? in.text(root, "camera_name") : "unknown";

  const auto k = in.matrix(root, "camera_matrix", 3, 3);
  for (int i = 0; i < 9; ++i) info.K(i / 3, i % 3) = k[static_cast<std::size_t>(i)];
  if (info.K(0, 0) <= 0 || info.K(1, 1) <= 0 || info.K(1, 0) != 0 || info.K(2, 0) != 0 ||
      info.K(2, 1) != 0 || info.K(2, 2) != 1.0) {
    in.fail("camera_matrix", "must be [fx, 0, cx, 0, fy, cy, 0, 0, 1] with fx, fy > 0");
  }

  info.distortion_model = in.text(root, "distortion_model");
  const std::size_t n_d = distortion_count(info.distortion_model);
  if (n_d == 0) {
    in.fail("distortion_model", "is '" + info.distortion_model +
                                    "'; rig.yaml takes plumb_bob or rational_polynomial (OpenCV's "
                                    "pinhole distortion; fisheye 'equidistant' is not supported)");
  }
  info.D = in.matrix(root, "distortion_coefficients", 1, static_cast<int>(n_d));

  const auto r = in.matrix(root, "rectification_matrix", 3, 3);
  for (int i = 0; i < 9; ++i) info.R(i / 3, i % 3) = r[static_cast<std::size_t>(i)];
  if (!is_rotation(info.R)) {
    in.fail("rectification_matrix", "must be a rotation matrix (orthonormal, det +1), row-major");
  }

  const auto p = in.matrix(root, "projection_matrix", 3, 4);
  for (int i = 0; i < 12; ++i) info.P(i / 4, i % 4) = p[static_cast<std::size_t>(i)];
  if (info.P(0, 0) <= 0 || info.P(1, 1) <= 0 || info.P(1, 0) != 0 || info.P(2, 0) != 0 ||
      info.P(2, 1) != 0 || info.P(2, 2) != 1.0) {
    in.fail("projection_matrix",
            "must be [fx', 0, cx', Tx, 0, fy', cy', Ty, 0, 0, 1, 0] with fx', fy' > 0");
  }
  return info;
}

RosCameraInfo load_ros_camera_info(const std::filesystem::path& file) {
  return parse_ros_camera_info(
      read_file(file, "ROS camera_info file", "give the path of a ROS camera_info YAML file"),
      file.string());
}

std::string format_ros_camera_info(const RosCameraInfo& info) {
  std::string out = fmt::format("image_width: {}\nimage_height: {}\ncamera_name: {}\n", info.width,
                                info.height, info.camera_name);
  // Row-major copies: Eigen stores column-major.
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K = info.K;
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = info.R;
  const Eigen::Matrix<double, 3, 4, Eigen::RowMajor> P = info.P;
  out += matrix_text("camera_matrix", 3, 3, K.data());
  out += "distortion_model: " + info.distortion_model + "\n";
  out += matrix_text("distortion_coefficients", 1, static_cast<int>(info.D.size()), info.D.data());
  out += matrix_text("rectification_matrix", 3, 3, R.data());
  out += matrix_text("projection_matrix", 3, 4, P.data());
  return out;
}

void save_ros_camera_info(const RosCameraInfo& info, const std::filesystem::path& file) {
  std::ofstream out(file);
  out << format_ros_camera_info(info);
  out.close();
  if (!out) {
    throw std::runtime_error("cannot write " + file.string() + "; check the directory exists");
  }
}

RosStereoCameraInfo ros_camera_info_from_rig(const StereoCalibration& rig,
                                             const std::string& left_name,
                                             const std::string& right_name) {
  if (rig.left.width != rig.right.width || rig.left.height != rig.right.height) {
    throw std::invalid_argument(fmt::format(
        "ROS camera_info: the left camera is {}x{} but the right {}x{}; ROS's stereo pair "
        "is rectified at one image size",
        rig.left.width, rig.left.height, rig.right.width, rig.right.height));
  }
  RosStereoCameraInfo out;
  const auto fill = [&](const CameraCalibration& c, const std::string& name, RosCameraInfo& info) {
    info.camera_name = name;
    info.width = c.width;
    info.height = c.height;
    info.K = c.K;
    info.D = c.D;
    // A shorter plumb-bob list means the missing terms are zero (OpenCV reads it that way).
    if (info.D.size() <= 5) {
      info.D.resize(5, 0.0);
      info.distortion_model = "plumb_bob";
    } else if (info.D.size() == 8) {
      info.distortion_model = "rational_polynomial";
    } else {
      throw std::invalid_argument(fmt::format(
          "ROS camera_info: {} has {} distortion coefficients; ROS has models for 5 (plumb_bob) "
          "and 8 (rational_polynomial) only",
          name, c.D.size()));
    }
  };
  fill(rig.left, left_name, out.left);
  fill(rig.right, right_name, out.right);

  // ROS's StereoCalibrator.set_alpha(0): stereoRectify's default flags (zero disparity).
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(to_cv(rig.left.K), cv::Mat(out.left.D, true), to_cv(rig.right.K),
                    cv::Mat(out.right.D, true), cv::Size(rig.left.width, rig.left.height),
                    to_cv(rig.R), to_cv(rig.T), R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0);
  out.left.R = from_cv<3, 3>(R1);
  out.right.R = from_cv<3, 3>(R2);
  out.left.P = from_cv<3, 4>(P1);
  out.right.P = from_cv<3, 4>(P2);
  return out;
}

StereoCalibration rig_from_ros_camera_info(const RosCameraInfo& left, const RosCameraInfo& right) {
  const std::string ln = name_of(left, "left");
  const std::string rn = name_of(right, "right");
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error(ln + " and " + rn + ": " + what);
  };
  if (left.width != right.width || left.height != right.height) {
    fail(
        fmt::format("image_width x image_height differ ({}x{} and {}x{}); both files of a ROS "
                    "stereo calibration have one size: are they from the same calibration?",
                    left.width, left.height, right.width, right.height));
  }
  // One stereo rectification gives both cameras the same rectified focal length.
  const auto differ = [](double a, double b) { return std::abs(a - b) > 1e-6 * std::abs(a); };
  if (differ(left.P(0, 0), right.P(0, 0)) || differ(left.P(1, 1), right.P(1, 1))) {
    fail(
        fmt::format("projection_matrix focal lengths differ (fx' {} and {}, fy' {} and {}); "
                    "the files are not the two halves of one stereo calibration",
                    left.P(0, 0), right.P(0, 0), left.P(1, 1), right.P(1, 1)));
  }
  const Eigen::Vector3d t = rectified_offset(right) - rectified_offset(left);
  if (t.norm() < 1e-9) {
    fail(
        "projection_matrix has no baseline (the right camera's P[0][3] = -fx' * baseline is 0 "
        "in both); these look like two monocular calibrations, not a stereo pair");
  }
  // The right camera sits at -t in the rectified frame, so a horizontal pair has t.x < 0.
  if (t.x() > 0.5 * t.norm()) {
    fail(
        fmt::format("the camera given as right sits {:.4f} m to the left of the one given as "
                    "left (P[0][3] of {} is {}, expected -fx' * baseline < 0): the left and right "
                    "files are swapped",
                    t.x(), rn, right.P(0, 3)));
  }
  StereoCalibration rig;
  rig.left = CameraCalibration{left.width, left.height, left.K, left.D};
  rig.right = CameraCalibration{right.width, right.height, right.K, right.D};
  // x_rect = R_i x_i and x_rect_right = x_rect_left + t, so x_right = R2^T R1 x_left + R2^T t.
  const Eigen::Matrix3d R1 = nearest_rotation(left.R);
  const Eigen::Matrix3d R2 = nearest_rotation(right.R);
  rig.R = nearest_rotation(R2.transpose() * R1);
  rig.T = R2.transpose() * t;
  return rig;
}

}  // namespace hmc::model
