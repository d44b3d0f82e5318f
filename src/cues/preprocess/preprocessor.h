// The preprocessing stage: StereoFrame (native, unrectified) -> PreprocessedFrame
// (rectified, resized, white-balanced BGR and grey, with T_W_C at the capture pan/tilt).
// Order: one remap per image (undistort + rectify + crop/resize), then white balance on the
// small image. Per-channel gains commute with the remap's linear interpolation, so balancing
// after the remap gives the same result for a fraction of the pixels.
// Thread-safety: process_camera(0, ...) and process_camera(1, ...) of the same frame may run
// in parallel (each touches only its camera's images and white-balance state); otherwise use
// one thread at a time.
#pragma once

#include <memory>

#include "core/config.h"
#include "core/stereo_frame.h"
#include "cues/preprocess/preprocessed_frame.h"
#include "cues/preprocess/rectifier.h"
#include "cues/preprocess/white_balance.h"
#include "model/stereo_rig.h"

namespace hmc::cues {

struct PreprocessConfig {
  /// White balance of each image after the remap.
  WhiteBalanceConfig white_balance;

  template <typename Archive>
  void serialize(Archive& a) {
    a("white_balance", white_balance);
  }
};

class Preprocessor {
 public:
  /// `rig` must outlive the preprocessor.
  Preprocessor(const model::StereoRig& rig, const PreprocessConfig& config = {});

  /// Both cameras and the metadata. Throws std::invalid_argument (naming the camera) for an
  /// empty image or one whose size differs from the calibration.
  void process(const StereoFrame& in, PreprocessedFrame& out);
  /// One camera (0 left, 1 right): remap, white balance, grey.
  void process_camera(int camera, const StereoFrame& in, PreprocessedFrame& out);
  /// Copies seq, timestamps, pan/tilt and computes T_W_C.
  void process_metadata(const StereoFrame& in, PreprocessedFrame& out) const;

  const Rectifier& rectifier() const { return rectifier_; }
  const WhiteBalance& white_balance(int camera) const { return white_balance_[camera]; }

 private:
  const model::StereoRig& rig_;
  PreprocessConfig config_;
  Rectifier rectifier_;
  WhiteBalance white_balance_[2];
  cv::Mat grey_scratch_[2];  ///< remap target for mono cameras, per camera
};

}  // namespace hmc::cues
