#include "model/stereo_rig.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <string>

#include "model/body_model.h"

namespace hmc::model {
namespace {

cv::Mat to_cv(const Eigen::Matrix3d& m) {
  cv::Mat out(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

}  // namespace

StereoRig::StereoRig(const StereoCalibration& calib, cv::Size processing_size)
    : calib_(calib), size_(processing_size) {
  if (processing_size.width <= 0 || processing_size.height <= 0) {
    throw std::invalid_argument("StereoRig: processing size must be positive, got " +
                                std::to_string(processing_size.width) + "x" +
                                std::to_string(processing_size.height));
  }
  if (calib.left.width != calib.right.width || calib.left.height != calib.right.height) {
    throw std::invalid_argument(
        "StereoRig: left and right image sizes differ in the calibration; both cameras must "
        "deliver the same size (crop or bin one of them)");
  }
  if (calib.T.norm() < 1e-4) throw std::invalid_argument("StereoRig: zero baseline");
  if (std::abs(calib.T.x()) < 0.5 * calib.T.norm()) {
    throw std::invalid_argument(
        "StereoRig: the baseline is not horizontal (|T.x| < |T|/2); hmc expects a side-by-side "
        "head with the right camera at +x of the left");
  }
  const cv::Size full(calib.left.width, calib.left.height);
  cv::Mat Q;
  cv::stereoRectify(to_cv(calib.left.K), cv::Mat(calib.left.D), to_cv(calib.right.K),
                    cv::Mat(calib.right.D), full, to_cv(calib.R),
                    cv::Mat(cv::Vec3d(calib.T.x(), calib.T.y(), calib.T.z())), R1_, R2_, P1_, P2_,
                    Q, cv::CALIB_ZERO_DISPARITY, 0.0, full);
  // Scale the rectified projections to the processing size; pixel centres stay centres.
  const double sx = static_cast<double>(size_.width) / full.width;
  const double sy = static_cast<double>(size_.height) / full.height;
  for (cv::Mat* P : {&P1_, &P2_}) {
    P->row(0) *= sx;
    P->row(1) *= sy;
    P->at<double>(0, 2) += 0.5 * sx - 0.5;
    P->at<double>(1, 2) += 0.5 * sy - 0.5;
  }
  fx_ = P1_.at<double>(0, 0);
  fy_ = P1_.at<double>(1, 1);
  cx_ = P1_.at<double>(0, 2);
  cy_ = P1_.at<double>(1, 2);
  baseline_ = -P2_.at<double>(0, 3) / P2_.at<double>(0, 0);
  if (!(baseline_ > 0.0)) {
    throw std::invalid_argument(
        "StereoRig: the right camera is not at +x of the left after rectification; check that T "
        "maps left-camera coordinates into the right camera (T.x < 0 for a right camera on the "
        "right)");
  }
  Eigen::Matrix3d R1;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R1(r, c) = R1_.at<double>(r, c);
  }
  // R1 maps unrectified left-camera coordinates into the rectified frame C.
  T_cam_C_.linear() = R1.transpose();
}

Eigen::Isometry3d StereoRig::T_W_C(double pan_rad, double tilt_rad) const {
  if (!calib_.ptu) return T_cam_C_;
  return calib_.ptu->T_W_cam(pan_rad, tilt_rad) * T_cam_C_;
}

Eigen::Vector3d StereoRig::triangulate(const Eigen::Vector2d& left_px,
                                       const Eigen::Vector2d& right_px) const {
  const double disparity = left_px.x() - right_px.x();
  const double z = fx_ * baseline_ / disparity;
  const double y_px = 0.5 * (left_px.y() + right_px.y());
  return {(left_px.x() - cx_) * z / fx_, (y_px - cy_) * z / fy_, z};
}

}  // namespace hmc::model
