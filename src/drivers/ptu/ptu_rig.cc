#include "drivers/ptu/ptu_rig.h"

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <utility>

#include "core/config.h"

namespace hmc::drivers {
namespace {

/// A mount transform beside the driver keys; its values are read by model/calibration.h,
/// claimed here so that strictness covers the rest of the section.
struct MountTransform {
  std::array<double, 9> R{};
  std::array<double, 3> T{};
  template <typename Archive>
  void serialize(Archive& a) {
    a("R", R);
    a("T", T);
  }
};

struct PtuRigSection {
  PtuConfig driver;
  std::optional<MountTransform> T_W_base;
  std::optional<MountTransform> T_tilt_C;
  template <typename Archive>
  void serialize(Archive& a) {
    driver.serialize(a);
    a("T_W_base", T_W_base);
    a("T_tilt_C", T_tilt_C);
  }
};

std::optional<PtuConfig> from_root(const YAML::Node& root, const std::string& source) {
  if (!root || !root.IsMap()) throw config::ConfigError(source + ": top level must be a map");
  const YAML::Node ptu = root["ptu"];
  if (!ptu || ptu.IsNull()) return std::nullopt;
  config::Loader loader(ptu, source, "ptu");
  if (!ptu.IsMap()) loader.fail(ptu, "ptu", "must be a map, e.g. {port: /dev/ttyUSB0, baud: 9600}");
  PtuRigSection section;
  section.serialize(loader);
  loader.reject_unknown_keys();
  if (!ptu["port"]) return std::nullopt;
  try {
    section.driver.validate();
  } catch (const config::ConfigError& e) {
    throw config::ConfigError(source + ": ptu." + e.what());
  }
  return section.driver;
}

}  // namespace

std::optional<PtuConfig> load_ptu_rig(const std::filesystem::path& rig_yaml) {
  return from_root(config::read_yaml_file(rig_yaml), rig_yaml.string());
}

std::optional<PtuConfig> parse_ptu_rig(const std::string& yaml_text, const std::string& source) {
  return from_root(config::parse_yaml(yaml_text, source), source);
}

PanTiltStampedSource::PanTiltStampedSource(std::unique_ptr<StereoSource> inner,
                                           const PanTilt& pan_tilt, bool use_capture_time)
    : inner_(std::move(inner)), pan_tilt_(pan_tilt), use_capture_time_(use_capture_time) {
  if (!inner_) throw std::invalid_argument("PanTiltStampedSource: no source to wrap");
}

bool PanTiltStampedSource::next(StereoFrame& out) {
  if (!inner_->next(out)) return false;
  const int64_t t_ns =
      use_capture_time_ ? out.t_capture_ns : out.t_left_ns + (out.t_right_ns - out.t_left_ns) / 2;
  if (const std::optional<PanTiltSample> at = pan_tilt_.pan_tilt_at(t_ns)) {
    out.pan_rad = at->pan_rad;
    out.tilt_rad = at->tilt_rad;
    ++stamped_;
  } else {
    ++unstamped_;
  }
  return true;
}

SourceStats PanTiltStampedSource::stats() const {
  SourceStats s = inner_->stats();
  const PanTiltStats p = pan_tilt_.stats();
  s.detail += fmt::format(
      "{}ptu: {} frames stamped, {} unstamped; {} commands sent, {} polls, "
      "{} timeouts, {} disconnects",
      s.detail.empty() ? "" : "; ", stamped_, unstamped_, p.commands_sent, p.polls, p.timeouts,
      p.disconnects);
  return s;
}

}  // namespace hmc::drivers
