// ROS camera_info YAML files (camera_calibration_parsers' format, as ROS's stereo calibrator
// writes left.yaml / right.yaml) to and from the rig.yaml model (model/calibration.h).
//
//   image_width: 640
//   image_height: 480
//   camera_name: stereo_left
//   camera_matrix: {rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
//   distortion_model: plumb_bob            (k1 k2 p1 p2 k3; rational_polynomial: 8 numbers)
//   distortion_coefficients: {rows: 1, cols: 5, data: [...]}
//   rectification_matrix: {rows: 3, cols: 3, data: [...]}   R1 / R2 of cv::stereoRectify
//   projection_matrix: {rows: 3, cols: 4, data: [...]}      P1 / P2; right P[0][3] = -fx' * B
//
// All matrices are row-major. Units: pixels, metres (P's Tx column is fx' times metres).
// Thread-safety: reentrant functions.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "model/calibration.h"

namespace hmc::model {

/// One sensor_msgs/CameraInfo as a camera_info YAML file holds it.
struct RosCameraInfo {
  std::string source;  ///< the file it was read from (for messages); empty when built here
  std::string camera_name;
  int width = 0;   ///< px
  int height = 0;  ///< px
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  std::string distortion_model = "plumb_bob";
  std::vector<double> D;                            ///< OpenCV order, 5 (plumb_bob) or 8 numbers
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< rectification rotation, x_rect = R x_cam
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();  ///< rectified projection
};

struct RosStereoCameraInfo {
  RosCameraInfo left;
  RosCameraInfo right;
};

/// Parses camera_info YAML text; `source` names it in messages. Strict: throws
/// std::runtime_error naming the source and key for a missing or unknown key, a matrix whose
/// rows/cols/data do not have the required size, a distortion model other than plumb_bob or
/// rational_polynomial, or a camera matrix or rectification matrix of the wrong form.
RosCameraInfo parse_ros_camera_info(const std::string& yaml_text, const std::string& source);
/// Reads a camera_info YAML file (same errors; also for a missing file).
RosCameraInfo load_ros_camera_info(const std::filesystem::path& file);

/// The YAML text, laid out as ROS's camera calibrator writes it, with every number written to
/// full double precision (ROS's own files keep 5 to 8 decimals).
std::string format_ros_camera_info(const RosCameraInfo& info);
/// Writes the file; throws std::runtime_error naming it when it cannot be written.
void save_ros_camera_info(const RosCameraInfo& info, const std::filesystem::path& file);

/// The two camera_info messages of `rig` as ROS's stereo calibrator computes them:
/// cv::stereoRectify with CALIB_ZERO_DISPARITY and alpha 0. Throws std::invalid_argument when
/// the cameras differ in image size (ROS's stereo pair has one size) or when a camera's
/// distortion has a length ROS has no model for (plumb_bob takes up to 5, rational_polynomial 8).
RosStereoCameraInfo ros_camera_info_from_rig(const StereoCalibration& rig,
                                             const std::string& left_name = "stereo_left",
                                             const std::string& right_name = "stereo_right");

/// The rig of a left and a right camera_info (K, D as they are; R = R2^T R1 and
/// T = R2^T (t2 - t1) with t = P[:, :3]^-1 P[:, 3]). Throws std::runtime_error naming the
/// files when they cannot be one stereo pair: different image sizes, different rectified
/// focal lengths or rows, no baseline, or the left and right files given the other way round.
StereoCalibration rig_from_ros_camera_info(const RosCameraInfo& left, const RosCameraInfo& right);

}  // namespace hmc::model
