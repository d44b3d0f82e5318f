#include "sim/render/camera_effects.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace hmc::sim {
namespace {

// SplitMix64: a counter-based mix, so each (seed, frame, camera) gets its own stream.
uint64_t mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

constexpr double kTwoPi = 6.283185307179586;

// Linear sRGB (B, G, R) of a blackbody at `kelvin`, luminance Y = 1: the Planckian locus
// chromaticity by the cubic-spline fit of Kang et al. (2002, J. Korean Phys. Soc. 41, 865;
// 1667..25000 K), then xyY -> XYZ -> linear sRGB with the IEC 61966-2-1 matrix.
cv::Vec3d blackbody_bgr(double kelvin) {
  const double t = kelvin, t2 = t * t, t3 = t2 * t;
  const double x = t <= 4000.0 ? -0.2661239e9 / t3 - 0.2343589e6 / t2 + 0.8776956e3 / t + 0.179910
                               : -3.0258469e9 / t3 + 2.1070379e6 / t2 + 0.2226347e3 / t + 0.240390;
  const double x2 = x * x, x3 = x2 * x;
  const double y = t <= 2222.0   ? -1.1063814 * x3 - 1.34811020 * x2 + 2.18555832 * x - 0.20219683
                   : t <= 4000.0 ? -0.9549476 * x3 - 1.37418593 * x2 + 2.09137015 * x - 0.16748867
                                 : 3.0817580 * x3 - 5.87338670 * x2 + 3.75112997 * x - 0.37001483;
  const double X = x / y, Y = 1.0, Z = (1.0 - x - y) / y;
  const double r = 3.2406 * X - 1.5372 * Y - 0.4986 * Z;
  const double g = -0.9689 * X + 1.8758 * Y + 0.0415 * Z;
  const double b = 0.0557 * X - 0.2040 * Y + 1.0570 * Z;
  return {b, g, r};
}

// The cast of light at `kelvin` on a camera white-balanced for 6500 K, after an auto white
// balance that removes `correction` of it (in log gain, as AWB gains multiply); scaled to
// keep the Rec. 709 luminance, since brightness is its own setting.
cv::Vec3d light_cast_bgr(double kelvin, double correction) {
  if (kelvin == 6500.0) return {1.0, 1.0, 1.0};  // exactly: default worlds stay byte-identical
  const cv::Vec3d at = blackbody_bgr(kelvin), ref = blackbody_bgr(6500.0);
  cv::Vec3d cast;
  for (int c = 0; c < 3; ++c) {
    cast[c] = std::pow(std::max(at[c], 1e-3) / ref[c], 1.0 - correction);
  }
  const double luminance = 0.0722 * cast[0] + 0.7152 * cast[1] + 0.2126 * cast[2];
  return cast / luminance;
}

}  // namespace

CameraEffects::CameraEffects(const model::CameraCalibration& calib, int camera,
                             const CameraEffectsConfig& config, uint64_t seed,
                             double optics_blur_px)
    : calib_(calib),
      camera_(camera),
      config_(config),
      seed_(seed),
      optics_blur_px_(optics_blur_px) {
  if (calib.width <= 0 || calib.height <= 0) {
    throw std::invalid_argument("CameraEffects: camera image size must be positive");
  }
  const cv::Size size(calib.width, calib.height);
  const double fx = calib.K(0, 0), fy = calib.K(1, 1), cx = calib.K(0, 2), cy = calib.K(1, 2);
  // Where each output (distorted) pixel looks in the ideal pinhole image with the same K.
  std::vector<cv::Point2f> distorted;
  distorted.reserve(static_cast<std::size_t>(size.area()));
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) distorted.emplace_back(u, v);
  }
  std::vector<cv::Point2f> ideal = distorted;
  const bool distort = config.distortion && !calib.D.empty();
  if (distort) {
    cv::Mat K(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = calib.K(r, c);
    }
    // Iterate to convergence: the default 5 iterations leave ~0.1 px at the corners.
    cv::undistortPoints(
        distorted, ideal, K, cv::Mat(calib.D), cv::noArray(), K,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-6));
  }
  float min_u = 0, min_v = 0, max_u = size.width - 1.0f, max_v = size.height - 1.0f;
  for (const auto& p : ideal) {
    min_u = std::min(min_u, p.x);
    min_v = std::min(min_v, p.y);
    max_u = std::max(max_u, p.x);
    max_v = std::max(max_v, p.y);
  }
  // A few pixels more than needed, for bilinear interpolation at the border.
  const int left = static_cast<int>(std::ceil(-min_u)) + 4;
  const int top = static_cast<int>(std::ceil(-min_v)) + 4;
  const int right = static_cast<int>(std::ceil(max_u - (size.width - 1))) + 4;
  const int bottom = static_cast<int>(std::ceil(max_v - (size.height - 1))) + 4;
  canvas_.size = cv::Size(size.width + left + right, size.height + top + bottom);
  canvas_.fx = fx;
  canvas_.fy = fy;
  canvas_.cx = cx + left;
  canvas_.cy = cy + top;
  cv::Mat map_x(size, CV_32F), map_y(size, CV_32F);
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      const cv::Point2f& p = ideal[static_cast<std::size_t>(v) * size.width + u];
      map_x.at<float>(v, u) = p.x + left;
      map_y.at<float>(v, u) = p.y + top;
    }
  }
  cv::convertMaps(map_x, map_y, map1_, map2_, CV_16SC2, false);
  cv::Mat unused;
  cv::convertMaps(map_x, map_y, map_nearest_, unused, CV_16SC2, true);

  vignette_.create(size, CV_32F);
  const double r_max2 = cx * cx + cy * cy;
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      const double r2 = ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / r_max2;
      vignette_.at<float>(v, u) = static_cast<float>(1.0 - config.vignetting * r2);
    }
  }
  // A bank of standard normal samples twice the image; each frame reads it from its own offset.
  const std::size_t values = static_cast<std::size_t>(size.area()) * 3;
  noise_.resize(2 * values);
  cv::RNG rng(mix64(seed ^ (0xC0FFEEull + static_cast<uint64_t>(camera))));
  cv::Mat bank(1, static_cast<int>(noise_.size()), CV_32F, noise_.data());
  rng.fill(bank, cv::RNG::NORMAL, 0.0, 1.0);
  for (int i = 0; i < 4; ++i) {
    phase_[i] = kTwoPi * static_cast<double>(mix64(seed * 4 + i + 16 * camera) % 100000) / 1e5;
  }
  flicker_phase_ = kTwoPi * static_cast<double>(mix64(seed ^ 0xF11C3Bull) % 100000) / 1e5;
  light_cast_ = light_cast_bgr(config.colour_temperature_k, config.white_balance_correction);
}

double CameraEffects::light_level(double t_s) const {
  return config_.brightness *
         (1.0 +
          config_.flicker_amplitude * std::sin(kTwoPi * config_.flicker_hz * t_s + flicker_phase_));
}

cv::Vec3f CameraEffects::gains(double t_s) const {
  const double g =
      1.0 + config_.gain_drift * std::sin(kTwoPi * t_s / config_.gain_period_s + phase_[0]);
  const double exposure = camera_ == 1 ? config_.right_exposure : 1.0;
  const double light = light_level(t_s);
  cv::Vec3f out;
  for (int c = 0; c < 3; ++c) {
    // Blue and red drift in opposite senses, as an auto white balance hunting between casts.
    const double period = config_.white_balance_period_s * (1.0 + 0.37 * c);
    const double cast = (c == 1 ? 0.3 : 1.0) * config_.white_balance_drift *
                        std::sin(kTwoPi * t_s / period + phase_[1 + c]);
    // The light's factors are exactly 1 by default: the product, and the images, are unchanged.
    out[c] = static_cast<float>(g * exposure * (1.0 + cast) * (light * light_cast_[c]));
  }
  return out;
}

void CameraEffects::apply(const cv::Mat& canvas, const cv::Mat& labels, double t_s, uint64_t frame,
                          cv::Mat& out, cv::Mat& labels_out, cv::Mat& scratch) const {
  if (canvas.type() != CV_32FC3 || canvas.size() != canvas_.size) {
    throw std::invalid_argument("CameraEffects::apply: canvas must be CV_32FC3 of canvas() size");
  }
  cv::remap(canvas, scratch, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  if (optics_blur_px_ > 0) {
    cv::GaussianBlur(scratch, scratch, cv::Size(0, 0), optics_blur_px_, 0, cv::BORDER_REPLICATE);
  }
  if (!labels.empty()) {
    cv::remap(labels, labels_out, map_nearest_, cv::noArray(), cv::INTER_NEAREST,
              cv::BORDER_REPLICATE);
  }
  const cv::Vec3f gain = gains(t_s);
  const cv::Size size(calib_.width, calib_.height);
  out.create(size, CV_8UC3);
  const std::size_t values = static_cast<std::size_t>(size.area()) * 3;
  const std::size_t offset =
      mix64(seed_ ^ mix64(frame * 2 + static_cast<uint64_t>(camera_))) % (noise_.size() - values);
  const float* noise = noise_.data() + offset;
  const float read2 = static_cast<float>(config_.read_noise * config_.read_noise);
  const float shot = static_cast<float>(config_.shot_noise);
  for (int v = 0; v < size.height; ++v) {
    const float* in = scratch.ptr<float>(v);
    const float* vig = vignette_.ptr<float>(v);
    uint8_t* o = out.ptr<uint8_t>(v);
    for (int u = 0; u < size.width; ++u) {
      for (int c = 0; c < 3; ++c) {
        const float signal = std::max(0.0f, in[3 * u + c] * gain[c] * vig[u]);
        const float sigma = std::sqrt(read2 + shot * signal);
        const float value = signal + sigma * (*noise++);
        o[3 * u + c] = static_cast<uint8_t>(std::clamp(value + 0.5f, 0.0f, 255.0f));
      }
    }
  }
}

}  // namespace hmc::sim
