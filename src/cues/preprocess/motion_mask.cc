#include "cues/preprocess/motion_mask.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace hmc::cues {

MotionMask::MotionMask(const MotionMaskConfig& config) : config_(config) {
  if (config_.dilate_px > 0) {
    const int k = 2 * config_.dilate_px + 1;
    kernel_ = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k));
  }
}

void MotionMask::reset() { has_previous_ = false; }

void MotionMask::process(const cv::Mat& grey, int64_t t_ns, cv::Mat& mask) {
  if (grey.empty() || grey.type() != CV_8UC1) {
    throw std::invalid_argument("MotionMask: expected a non-empty 8-bit grey image");
  }
  mask.create(grey.size(), CV_8UC1);
  if (!has_previous_ || previous_.size() != grey.size()) {
    grey.copyTo(previous_);
    last_motion_s_.create(grey.size(), CV_32F);
    // As if every pixel last moved so that it stays "moving" for first_frame_motion_s.
    const double first =
        config_.first_frame_motion_s < 0.0 ? config_.memory_s : config_.first_frame_motion_s;
    last_motion_s_.setTo(static_cast<float>(first - config_.memory_s));
    t0_ns_ = t_ns;
    has_previous_ = true;
    mask.setTo(255);
    return;
  }
  const float t_s = static_cast<float>(static_cast<double>(t_ns - t0_ns_) * 1e-9);
  cv::absdiff(grey, previous_, diff_);
  cv::threshold(diff_, moving_, config_.threshold - 1, 255, cv::THRESH_BINARY);
  if (!kernel_.empty()) cv::dilate(moving_, moving_, kernel_);
  last_motion_s_.setTo(t_s, moving_);
  // A pixel is moving if it moved within the memory window (the first frame counts).
  cv::compare(last_motion_s_, t_s - static_cast<float>(config_.memory_s), mask, cv::CMP_GE);
  grey.copyTo(previous_);
}

}  // namespace hmc::cues
