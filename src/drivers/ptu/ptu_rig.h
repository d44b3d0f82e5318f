// The pan-tilt unit as part of a live rig: the driver settings under `ptu:` in rig.yaml, and a
// stereo source decorator that stamps each frame with the head's angles at capture time.
//
//   ptu:
//     port: /dev/ttyUSB0      # any PtuConfig key (ptu_config.h): baud, reply_timeout_ms, ...
//     baud: 9600
//     T_W_base: {R: [...], T: [...]}   # the mount calibration, read by model/calibration.h
//     T_tilt_C: {R: [...], T: [...]}
//
// Thread-safety: the loaders are reentrant. PanTiltStampedSource follows StereoSource (one
// consumer thread); the PanTilt it reads is thread-safe.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "drivers/ptu/pan_tilt.h"
#include "drivers/ptu/ptu_config.h"
#include "drivers/stereo_source.h"

namespace hmc::drivers {

/// The PTU driver settings of a live rig.yaml: nullopt when the rig has no `ptu:` section or
/// the section names no `port` (a mount calibration alone, e.g. in a recording's rig.yaml).
/// Strict: a key that is neither a PtuConfig field nor T_W_base / T_tilt_C throws
/// config::ConfigError naming the file, the key (ptu.<key>) and its line; so does a bad value.
std::optional<PtuConfig> load_ptu_rig(const std::filesystem::path& rig_yaml);
/// Same, from YAML text (`source` names it in messages).
std::optional<PtuConfig> parse_ptu_rig(const std::string& yaml_text, const std::string& source);

/// Wraps a source and sets each frame's pan_rad / tilt_rad to where the unit was when the
/// frame was exposed: pan_tilt_at() at the mean of t_left_ns and t_right_ns, which live
/// sources (AravisStereo) give in host monotonic time; with `use_capture_time` (sources whose
/// timestamps are on another clock, e.g. a replay) at t_capture_ns instead. Before the unit's
/// first measurement the source's own angles pass through and the frame is counted in
/// stats().detail as unstamped.
class PanTiltStampedSource final : public StereoSource {
 public:
  /// `pan_tilt` is not owned and must outlive this source.
  PanTiltStampedSource(std::unique_ptr<StereoSource> inner, const PanTilt& pan_tilt,
                       bool use_capture_time = false);

  bool next(StereoFrame& out) override;
  void stop() override { inner_->stop(); }
  SourceStats stats() const override;
  const model::StereoCalibration& calibration() const override { return inner_->calibration(); }

  /// Frames that left without a measured position (the unit had not answered yet).
  uint64_t unstamped() const { return unstamped_; }

 private:
  std::unique_ptr<StereoSource> inner_;
  const PanTilt& pan_tilt_;
  bool use_capture_time_;
  uint64_t stamped_ = 0;
  uint64_t unstamped_ = 0;
};

}  // namespace hmc::drivers
