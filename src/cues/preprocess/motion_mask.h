// Motion mask by frame differencing with a short memory: a pixel counts as moving if it
// changed by more than a threshold within the last `memory_s` seconds, so a person who stops
// for a few seconds is not lost at once (the paper's "moving edges" and masked skin).
// Thread-safety: stateful (previous frame and per-pixel last-motion times); one instance per
// consumer, used by one thread at a time.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "core/config.h"

namespace hmc::cues {

struct MotionMaskConfig {
  /// Grey-level change that counts as motion, 0..255.
  int threshold = 18;
  /// How long a pixel stays "moving" after it last changed, s.
  double memory_s = 3.0;
  /// Dilation radius applied to the raw difference, px (fills the inside of moving parts).
  int dilate_px = 4;
  /// How long every pixel counts as moving after the first frame (no history yet), s;
  /// negative means memory_s.
  double first_frame_motion_s = -1.0;

  template <typename Archive>
  void serialize(Archive& a) {
    a("threshold", threshold, config::Range{1, 255});
    a("memory_s", memory_s, config::Range{0.0, 60.0});
    a("dilate_px", dilate_px, config::Range{0, 50});
    a("first_frame_motion_s", first_frame_motion_s, config::Range{-1.0, 60.0});
  }
};

class MotionMask {
 public:
  explicit MotionMask(const MotionMaskConfig& config = {});

  /// Updates with the grey image of the frame taken at `t_ns` and writes the mask (CV_8UC1,
  /// 255 = moving) into `mask` (allocated once). On the first frame, and after a size change,
  /// every pixel counts as moving (for first_frame_motion_s): with no history nothing can be
  /// ruled out.
  void process(const cv::Mat& grey, int64_t t_ns, cv::Mat& mask);
  void reset();

 private:
  MotionMaskConfig config_;
  cv::Mat previous_;
  cv::Mat diff_;
  cv::Mat moving_;
  cv::Mat last_motion_s_;  ///< CV_32F: time of last motion, s since t0_ns_
  cv::Mat kernel_;
  int64_t t0_ns_ = 0;
  bool has_previous_ = false;
};

}  // namespace hmc::cues
