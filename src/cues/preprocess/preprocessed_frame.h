// The message the cues read: one stereo pair after white balance, undistortion,
// rectification and resizing to the processing size.
// Units: pixels of the processing size, metres, radians, nanoseconds. Frames: T_W_C maps the
// rectified left camera frame C into W (DESIGN.md).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>

#include "core/stereo_frame.h"

namespace hmc::cues {

/// A preprocessed stereo pair. Buffers are allocated once (by the Preprocessor on the first
/// frame, or by `allocate`) and then reused frame after frame. Copying shares pixel buffers.
struct PreprocessedFrame {
  uint64_t seq = 0;          ///< the source frame's sequence number
  int64_t t_left_ns = 0;     ///< left exposure timestamp, ns
  int64_t t_right_ns = 0;    ///< right exposure timestamp, ns
  int64_t t_capture_ns = 0;  ///< host monotonic capture time, ns
  double pan_rad = 0.0;      ///< pan at capture, rad
  double tilt_rad = 0.0;     ///< tilt at capture, rad
  /// Rectified left camera -> W at this frame's pan/tilt.
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();
  cv::Mat left;        ///< rectified BGR8, processing size
  cv::Mat right;       ///< rectified BGR8, processing size
  cv::Mat grey_left;   ///< CV_8UC1 of `left`
  cv::Mat grey_right;  ///< CV_8UC1 of `right`
  StageTimes stages;

  /// Allocates all four images at `size` (no-op when already so).
  void allocate(cv::Size size) {
    left.create(size, CV_8UC3);
    right.create(size, CV_8UC3);
    grey_left.create(size, CV_8UC1);
    grey_right.create(size, CV_8UC1);
  }
  cv::Size size() const { return left.size(); }
};

/// Throws std::invalid_argument naming `stage` unless `f` holds four non-empty images of the
/// same size with the expected types (BGR8 colour, 8-bit grey). `expected` may be empty to
/// accept any size.
void check_preprocessed(const PreprocessedFrame& f, const char* stage, cv::Size expected = {});

}  // namespace hmc::cues
