// The rectified stereo pair at the processing resolution, and the pan-tilt geometry.
//
// C is the rectified left camera frame (x right, y down, z forward). Rectification (OpenCV
// stereoRectify, zero disparity at infinity, alpha 0) makes both cameras share fx, fy, cx, cy;
// the right camera sits `baseline_m` along +x of C. The rig is scaled to the processing size,
// so pixel coordinates here are those of the preprocessed (rectified, resized) images.
// Thread-safety: immutable after construction; all methods const and reentrant.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "model/calibration.h"

namespace hmc::model {

class StereoRig {
 public:
  /// Throws std::invalid_argument for a degenerate calibration (zero baseline, sizes
  /// mismatched, processing size not positive).
  StereoRig(const StereoCalibration& calib, cv::Size processing_size);

  const StereoCalibration& calibration() const { return calib_; }
  cv::Size processing_size() const { return size_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  double baseline_m() const { return baseline_; }

  /// Rectification rotations and projections (OpenCV's R1, R2, P1, P2 at the processing size),
  /// for cv::initUndistortRectifyMap.
  const cv::Mat& R1() const { return R1_; }
  const cv::Mat& R2() const { return R2_; }
  const cv::Mat& P1() const { return P1_; }
  const cv::Mat& P2() const { return P2_; }

  /// T_W_C for the given pan/tilt (rad). Without a PTU mount, W is the unrectified left camera
  /// and pan/tilt are ignored.
  Eigen::Isometry3d T_W_C(double pan_rad, double tilt_rad) const;

  /// Projects a point in C into the left / right processed image, px. z must be > 0.
  Eigen::Vector2d project_left(const Eigen::Vector3d& p_C) const {
    return {fx_ * p_C.x() / p_C.z() + cx_, fy_ * p_C.y() / p_C.z() + cy_};
  }
  Eigen::Vector2d project_right(const Eigen::Vector3d& p_C) const {
    return {fx_ * (p_C.x() - baseline_) / p_C.z() + cx_, fy_ * p_C.y() / p_C.z() + cy_};
  }

  /// Triangulates a rectified correspondence (same row up to noise) into C. Disparity
  /// (left x - right x) must be > 0.
  Eigen::Vector3d triangulate(const Eigen::Vector2d& left_px,
                              const Eigen::Vector2d& right_px) const;

 private:
  StereoCalibration calib_;
  cv::Size size_;
  double fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0, baseline_ = 0;
  cv::Mat R1_, R2_, P1_, P2_;
  Eigen::Isometry3d T_cam_C_ = Eigen::Isometry3d::Identity();  ///< rectified -> physical left
};

}  // namespace hmc::model
