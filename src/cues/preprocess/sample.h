// Sampling of measurement maps at model points (per-particle hot path: inline, no allocation).
#pragma once

#include <opencv2/core.hpp>

namespace hmc::cues {

/// Value of a CV_32F map at the nearest pixel of (x, y) px, or `outside` beyond the image.
inline float sample_nearest(const cv::Mat& map, float x, float y, float outside) {
  if (!(x >= -0.5f && y >= -0.5f)) return outside;  // also rejects NaN
  const int ix = static_cast<int>(x + 0.5f);
  const int iy = static_cast<int>(y + 0.5f);
  if (ix >= map.cols || iy >= map.rows) return outside;
  return map.ptr<float>(iy)[ix];
}

}  // namespace hmc::cues
