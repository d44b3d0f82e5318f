#include "cues/preprocess/preprocessor.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace hmc::cues {

void check_preprocessed(const PreprocessedFrame& f, const char* stage, cv::Size expected) {
  const auto bad = [&](const std::string& what) {
    throw std::invalid_argument(std::string(stage) + ": " + what +
                                "; feed it the Preprocessor's output for this rig");
  };
  if (f.left.empty() || f.right.empty() || f.grey_left.empty() || f.grey_right.empty()) {
    bad("a preprocessed image is empty");
  }
  if (f.left.type() != CV_8UC3 || f.right.type() != CV_8UC3 || f.grey_left.type() != CV_8UC1 ||
      f.grey_right.type() != CV_8UC1) {
    bad("preprocessed images must be BGR8 (colour) and 8-bit grey");
  }
  const cv::Size s = f.left.size();
  if (f.right.size() != s || f.grey_left.size() != s || f.grey_right.size() != s) {
    bad("preprocessed images differ in size");
  }
  if (expected.width > 0 && s != expected) {
    bad("preprocessed images are " + std::to_string(s.width) + "x" + std::to_string(s.height) +
        " but the stage was built for " + std::to_string(expected.width) + "x" +
        std::to_string(expected.height));
  }
}

Preprocessor::Preprocessor(const model::StereoRig& rig, const PreprocessConfig& config)
    : rig_(rig),
      config_(config),
      rectifier_(rig),
      white_balance_{WhiteBalance(config.white_balance), WhiteBalance(config.white_balance)} {}

void Preprocessor::process(const StereoFrame& in, PreprocessedFrame& out) {
  process_metadata(in, out);
  process_camera(0, in, out);
  process_camera(1, in, out);
}

void Preprocessor::process_camera(int camera, const StereoFrame& in, PreprocessedFrame& out) {
  if (camera != 0 && camera != 1)
    throw std::invalid_argument("Preprocessor: camera must be 0 or 1");
  cv::Mat& colour = camera == 0 ? out.left : out.right;
  cv::Mat& grey = camera == 0 ? out.grey_left : out.grey_right;
  rectifier_.process(camera, camera == 0 ? in.left : in.right, colour, grey_scratch_[camera]);
  white_balance_[camera].process(colour);
  cv::cvtColor(colour, grey, cv::COLOR_BGR2GRAY);
}

void Preprocessor::process_metadata(const StereoFrame& in, PreprocessedFrame& out) const {
  out.seq = in.seq;
  out.t_left_ns = in.t_left_ns;
  out.t_right_ns = in.t_right_ns;
  out.t_capture_ns = in.t_capture_ns;
  out.pan_rad = in.pan_rad;
  out.tilt_rad = in.tilt_rad;
  out.T_W_C = rig_.T_W_C(in.pan_rad, in.tilt_rad);
  out.stages = in.stages;
}

}  // namespace hmc::cues
