// The message that flows through the tracker: one synchronised stereo pair.
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string_view>

namespace hmc {

/// One stage's time on one frame, for the profiler and the trace.
struct StageSpan {
  const char* stage = nullptr;  ///< static string naming the stage
  int64_t begin_ns = 0;         ///< host monotonic
  int64_t end_ns = 0;           ///< host monotonic
  uint32_t thread = 0;          ///< small id of the thread that ran it
};

/// Fixed-capacity list of stage spans (no allocation per frame). Not thread-safe: each stage
/// appends to its own frame's list from the one thread that runs it, or uses `slot`.
struct StageTimes {
  static constexpr int kCapacity = 24;
  std::array<StageSpan, kCapacity> spans{};
  int count = 0;

  void add(const StageSpan& s) {
    if (count < kCapacity) spans[count++] = s;
  }
  void clear() { count = 0; }
};

/// A synchronised stereo pair. Images are 8-bit BGR (or 8-bit grey from mono cameras) at the
/// camera's native size, unrectified. Copying shares the pixel buffers (cv::Mat semantics).
struct StereoFrame {
  uint64_t seq = 0;          ///< frame sequence number, strictly increasing within a source
  int64_t t_left_ns = 0;     ///< left exposure timestamp (device clock or recording), ns
  int64_t t_right_ns = 0;    ///< right exposure timestamp, ns
  int64_t t_capture_ns = 0;  ///< host monotonic time the source released the frame, ns
  double pan_rad = 0.0;      ///< pan-tilt pan angle at capture time, rad (0 without a PTU)
  double tilt_rad = 0.0;     ///< pan-tilt tilt angle at capture time, rad
  cv::Mat left;
  cv::Mat right;
  StageTimes stages;
};

}  // namespace hmc
