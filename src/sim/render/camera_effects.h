// What a real camera does to the ideal rendered image: lens distortion (the rig's K and D, so
// undistortion matters), vignetting, per-camera gain and white-balance casts that drift slowly,
// a slight exposure difference between the two cameras, and sensor noise (read + shot); and
// what the light does: overall brightness, the colour cast of its colour temperature (what the
// camera's auto white balance leaves of it) and mains flicker, alike in both cameras.
// Deterministic: the noise of (seed, frame, camera) is always the same.
// Thread-safety: CameraEffects is immutable after construction; apply() is const and may run
// for both cameras at once (callers own the output buffers).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/config.h"
#include "model/calibration.h"

namespace hmc::sim {

struct CameraEffectsConfig {
  /// Apply the rig's lens distortion (off gives a pinhole image with the same K).
  bool distortion = true;
  /// Read noise standard deviation, 8-bit levels.
  double read_noise = 1.5;
  /// Shot noise: variance added per level of signal, levels.
  double shot_noise = 0.05;
  /// Amplitude of the slow gain drift, relative.
  double gain_drift = 0.06;
  /// Period of the gain drift, s.
  double gain_period_s = 17.0;
  /// Amplitude of the per-channel white-balance cast drift, relative.
  double white_balance_drift = 0.05;
  /// Period of the white-balance drift, s.
  double white_balance_period_s = 29.0;
  /// Exposure of the right camera relative to the left, unitless.
  double right_exposure = 0.93;
  /// Darkening at the image corners, relative.
  double vignetting = 0.12;
  /// Scene brightness multiplier, applied before the noise, unitless.
  double brightness = 1.0;
  /// Correlated colour temperature of the light; the image takes the illuminant's RGB cast
  /// relative to 6500 K (none at exactly 6500), K.
  double colour_temperature_k = 6500.0;
  /// Fraction of that cast the camera's auto white balance removes (1 removes it all),
  /// unitless.
  double white_balance_correction = 0.7;
  /// Mains flicker of the lamps: brightness x (1 + amplitude sin(2 pi flicker_hz t + phase)),
  /// the phase from the seed, relative.
  double flicker_amplitude = 0.0;
  /// Frequency of the flicker (twice the mains frequency for most lamps), Hz.
  double flicker_hz = 100.0;

  template <typename Archive>
  void serialize(Archive& a) {
    a("distortion", distortion);
    a("read_noise", read_noise, config::Range{0.0, 50.0});
    a("shot_noise", shot_noise, config::Range{0.0, 5.0});
    a("gain_drift", gain_drift, config::Range{0.0, 0.5});
    a("gain_period_s", gain_period_s, config::Range{0.1, 1e6});
    a("white_balance_drift", white_balance_drift, config::Range{0.0, 0.5});
    a("white_balance_period_s", white_balance_period_s, config::Range{0.1, 1e6});
    a("right_exposure", right_exposure, config::Range{0.5, 2.0});
    a("vignetting", vignetting, config::Range{0.0, 0.8});
    a("brightness", brightness, config::Range{0.2, 3.0});
    a("colour_temperature_k", colour_temperature_k, config::Range{2000.0, 12000.0});
    a("white_balance_correction", white_balance_correction, config::Range{0.0, 1.0});
    a("flicker_amplitude", flicker_amplitude, config::Range{0.0, 0.5});
    a("flicker_hz", flicker_hz, config::Range{1.0, 1000.0});
  }
};

/// The ideal image a camera is rendered into before distortion: a pinhole view with the
/// camera's fx, fy and a principal point shifted by `margin` so that every pixel of the
/// distorted output has a source inside.
struct PinholeCanvas {
  cv::Size size;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< px, canvas coordinates
};

class CameraEffects {
 public:
  /// `camera` is 0 (left) or 1 (right); `optics_blur_px` is the sigma of the lens blur applied
  /// after distortion (0 for none), px. Precomputes the distortion maps and noise.
  CameraEffects(const model::CameraCalibration& calib, int camera,
                const CameraEffectsConfig& config, uint64_t seed, double optics_blur_px = 0.0);

  /// The canvas the renderer must fill for this camera.
  const PinholeCanvas& canvas() const { return canvas_; }

  /// Turns an ideal canvas (CV_32FC3, levels 0..255) into the camera's 8-bit BGR image at time
  /// t_s of frame `frame`; `labels` (CV_8U, canvas size) is distorted alike into
  /// `labels_out` (nearest neighbour) when not empty. `scratch` is reused.
  void apply(const cv::Mat& canvas, const cv::Mat& labels, double t_s, uint64_t frame, cv::Mat& out,
             cv::Mat& labels_out, cv::Mat& scratch) const;

  /// Gain per channel (B, G, R) at time t_s, including the exposure difference and the light
  /// (light_level and light_cast).
  cv::Vec3f gains(double t_s) const;

  /// The light's level at t_s: brightness times the flicker, the same in both cameras.
  double light_level(double t_s) const;
  /// The light's colour cast per channel (B, G, R) after white balance; 1 at 6500 K.
  const cv::Vec3d& light_cast() const { return light_cast_; }

 private:
  model::CameraCalibration calib_;
  int camera_;
  CameraEffectsConfig config_;
  uint64_t seed_;
  double optics_blur_px_;
  PinholeCanvas canvas_;
  cv::Mat map1_, map2_;       ///< fixed-point distortion maps output -> canvas
  cv::Mat map_nearest_;       ///< CV_16SC2 for labels
  cv::Mat vignette_;          ///< CV_32F, output size
  std::vector<float> noise_;  ///< standard normal bank, sampled at a per-frame offset
  double phase_[4] = {0, 0, 0, 0};
  double flicker_phase_ = 0;  ///< rad; from the seed alone, so both cameras see one lamp
  cv::Vec3d light_cast_{1.0, 1.0, 1.0};
};

}  // namespace hmc::sim
