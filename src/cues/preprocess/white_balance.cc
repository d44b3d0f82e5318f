#include "cues/preprocess/white_balance.h"

#include <algorithm>
#include <stdexcept>

namespace hmc::cues {

WhiteBalance::WhiteBalance(const WhiteBalanceConfig& config) : config_(config) { reset(); }

void WhiteBalance::reset() {
  initialised_ = false;
  gains_ = config_.mode == WhiteBalanceMode::kFixed ? config_.gains
                                                    : std::array<double, 3>{1.0, 1.0, 1.0};
}

void WhiteBalance::process(cv::Mat& image) {
  if (image.empty() || image.type() != CV_8UC3) {
    throw std::invalid_argument(
        "WhiteBalance: expected a non-empty BGR8 image; check the camera pixel format");
  }
  if (config_.mode == WhiteBalanceMode::kOff) return;
  if (config_.mode == WhiteBalanceMode::kGreyWorld) {
    std::array<double, 3> sum{0.0, 0.0, 0.0};
    double n = 0.0;
    const int step = config_.subsample;
    for (int y = 0; y < image.rows; y += step) {
      const cv::Vec3b* row = image.ptr<cv::Vec3b>(y);
      for (int x = 0; x < image.cols; x += step) {
        // Saturated pixels say nothing about the illuminant.
        const cv::Vec3b p = row[x];
        if (p[0] == 255 || p[1] == 255 || p[2] == 255) continue;
        sum[0] += p[0];
        sum[1] += p[1];
        sum[2] += p[2];
        n += 1.0;
      }
    }
    if (n > 0.0 && sum[0] > 0.0 && sum[1] > 0.0 && sum[2] > 0.0) {
      const double grey = (sum[0] + sum[1] + sum[2]) / 3.0;
      const double alpha = initialised_ ? config_.smoothing : 1.0;
      for (int c = 0; c < 3; ++c) {
        const double g = std::clamp(grey / sum[c], 1.0 / config_.max_gain, config_.max_gain);
        gains_[c] = (1.0 - alpha) * gains_[c] + alpha * g;
      }
      initialised_ = true;
    }
  }
  // A per-channel lookup table on the stack keeps this fast and allocation-free.
  std::array<std::array<uint8_t, 256>, 3> lut;
  for (int c = 0; c < 3; ++c) {
    for (int v = 0; v < 256; ++v) {
      lut[c][v] = cv::saturate_cast<uint8_t>(v * gains_[c]);
    }
  }
  for (int y = 0; y < image.rows; ++y) {
    cv::Vec3b* row = image.ptr<cv::Vec3b>(y);
    for (int x = 0; x < image.cols; ++x) {
      cv::Vec3b& p = row[x];
      p[0] = lut[0][p[0]];
      p[1] = lut[1][p[1]];
      p[2] = lut[2][p[2]];
    }
  }
}

}  // namespace hmc::cues
