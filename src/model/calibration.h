// Stereo calibration as stored in rig.yaml (DESIGN.md, "Recording format"): per camera K,
// distortion and size; R, T mapping left-camera coordinates into the right camera; optional
// pan-tilt mount; optional floor plane in W. OpenCV/ROS conventions. Units: pixels, metres.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace hmc::model {

struct CameraCalibration {
  int width = 0;                                    ///< image width, px
  int height = 0;                                   ///< image height, px
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  ///< intrinsics, px
  std::vector<double> D;  ///< distortion, OpenCV order (k1, k2, p1, p2[, k3...]); may be empty
};

/// Mount of the stereo head on the pan-tilt unit. The chain is
/// T_W_cam(pan, tilt) = T_W_base * Ry(pan) * Rx(tilt) * T_tilt_cam, where base and tilt frames
/// have camera-like axes (x right, y down, z forward): positive pan turns the head towards +x
/// (right in the image), positive tilt towards -y (up in the image).
struct PtuMount {
  Eigen::Isometry3d T_W_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_tilt_cam = Eigen::Isometry3d::Identity();  ///< "T_tilt_C" in rig.yaml

  /// The chain above: the (physical, unrectified) left camera in W at these angles, rad.
  Eigen::Isometry3d T_W_cam(double pan_rad, double tilt_rad) const;
};

/// The floor under the person, in W: what the robot knows of where its head is mounted above
/// the ground (rig.yaml `floor: {point: [x, y, z], up: [x, y, z]}`). Departs from DESIGN.md's
/// rig schema by this one optional key; without it the tracker does not know the floor.
struct FloorPlane {
  Eigen::Vector3d point_W = Eigen::Vector3d::Zero();  ///< a point on the floor, W, m
  Eigen::Vector3d up_W{0.0, -1.0, 0.0};               ///< unit normal pointing up, W

  /// Height of p_W above the floor, m (negative below it).
  double height_of(const Eigen::Vector3d& p_W) const { return up_W.dot(p_W - point_W); }
};

struct StereoCalibration {
  CameraCalibration left;
  CameraCalibration right;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< left camera -> right camera rotation
  Eigen::Vector3d T = Eigen::Vector3d::Zero();      ///< left camera -> right camera, m
  std::optional<PtuMount> ptu;
  std::optional<FloorPlane> floor;

  /// Baseline length |T|, m.
  double baseline() const { return T.norm(); }
  /// The right camera in left camera coordinates (the inverse of x_right = R x_left + T).
  Eigen::Isometry3d T_left_right() const;
};

/// Reads rig.yaml. Throws std::runtime_error naming the file and key for a missing file, a
/// missing or malformed key, or a misspelt one. Keys a live rig adds beside the calibration
/// (`source` per camera, top-level `sync`, driver keys under `ptu` such as `port`) are
/// accepted here and read by the drivers.
StereoCalibration load_stereo_calibration(const std::filesystem::path& file);

/// Same, from YAML text (`source` names it in messages).
StereoCalibration parse_stereo_calibration(const std::string& yaml_text, const std::string& source);

/// Writes rig.yaml (calibration keys only). Throws if the file cannot be written.
void save_stereo_calibration(const StereoCalibration& calib, const std::filesystem::path& file);
std::string format_stereo_calibration(const StereoCalibration& calib);

/// The central `width` x `height` window of each camera of `calib`: the same lenses and pixel
/// scale, a narrower field of view (principal points moved by half the size difference; what
/// a sensor's centred region of interest delivers). Throws std::invalid_argument naming the
/// sizes when the window is larger than a camera's image or not positive.
StereoCalibration central_crop(StereoCalibration calib, int width, int height);

/// A Bumblebee-class default head: 640x480, 12 cm baseline, ~60 degree horizontal field, mild
/// barrel distortion, no PTU.
StereoCalibration default_stereo_calibration();

}  // namespace hmc::model
