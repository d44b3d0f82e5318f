// Undistortion, stereo rectification and resizing to the processing size in one cv::remap per
// image. The maps are built once, at construction, from the rig (its R1/R2/P1/P2 are already
// at the processing size, so the remap also crops and resizes).
// Thread-safety: immutable after construction; process_left and process_right are const and
// may run in parallel with each other and with other frames' calls (distinct outputs).
#pragma once

#include <opencv2/core.hpp>

#include "model/stereo_rig.h"

namespace hmc::cues {

class Rectifier {
 public:
  /// Builds the maps. Throws std::invalid_argument for an empty calibration size.
  explicit Rectifier(const model::StereoRig& rig);

  /// Remaps a native-size, unrectified BGR8 (or grey, converted to BGR) image into `out`
  /// (BGR8 at the processing size; allocated on first use, then reused). Throws
  /// std::invalid_argument naming the camera for an empty image or one whose size is not the
  /// calibration's.
  void process_left(const cv::Mat& in, cv::Mat& out) const { remap(in, out, 0, nullptr); }
  void process_right(const cv::Mat& in, cv::Mat& out) const { remap(in, out, 1, nullptr); }
  /// Same for camera 0 (left) or 1 (right), with a caller-owned scratch image for grey input so
  /// that mono cameras do not allocate per frame either.
  void process(int camera, const cv::Mat& in, cv::Mat& out, cv::Mat& grey_scratch) const {
    remap(in, out, camera, &grey_scratch);
  }

  cv::Size native_size(int camera) const { return native_[camera]; }
  cv::Size processing_size() const { return size_; }

 private:
  void remap(const cv::Mat& in, cv::Mat& out, int camera, cv::Mat* grey_scratch) const;

  cv::Size size_;
  cv::Size native_[2];
  cv::Mat map1_[2];
  cv::Mat map2_[2];
};

}  // namespace hmc::cues
