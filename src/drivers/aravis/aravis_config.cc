#include "drivers/aravis/aravis_config.h"

#include <yaml-cpp/yaml.h>

#include "drivers/aravis/pixel_convert.h"

namespace hmc::drivers {

void CameraSourceConfig::validate() const {
  if (serial.empty() && user_id.empty() && address.empty()) {
    throw config::ConfigError(
        "source needs at least one of serial, user_id or address to find the camera "
        "(hmc-devices lists the cameras it sees)");
  }
  if (!pixel_format.empty() && !pixel_format_from_name(pixel_format)) {
    throw config::ConfigError("pixel_format '" + pixel_format + "' is not supported (" +
                              identity() + "); use one of " +
                              std::string(supported_pixel_formats()));
  }
  if ((width == 0) != (height == 0)) {
    throw config::ConfigError("width and height must both be 0 (calibrated size) or both set");
  }
}

std::string CameraSourceConfig::identity() const {
  std::string out;
  auto add = [&out](const std::string& what) { out += (out.empty() ? "" : ", ") + what; };
  if (!serial.empty()) add("serial '" + serial + "'");
  if (!user_id.empty()) add("user id '" + user_id + "'");
  if (!address.empty()) add("address " + address);
  return out.empty() ? std::string("no identity") : out;
}

void SyncConfig::validate() const {
  const double two_periods_ms = 2000.0 / frame_rate_hz;
  if (lost_timeout_ms < two_periods_ms) {
    throw config::ConfigError("lost_timeout_ms (" + std::to_string(lost_timeout_ms) +
                              ") must exceed two frame periods at frame_rate_hz, i.e. " +
                              std::to_string(static_cast<int>(two_periods_ms) + 1) + " ms");
  }
  if (mode == SyncMode::kSideBySide && pair_by == PairBy::kTriggerId) {
    throw config::ConfigError("pair_by trigger_id needs two cameras; side_by_side has one");
  }
}

PairBy SyncConfig::effective_pair_by() const {
  if (pair_by != PairBy::kAuto) return pair_by;
  return (mode == SyncMode::kSoftwareTrigger || mode == SyncMode::kHardwareTrigger)
             ? PairBy::kTriggerId
             : PairBy::kTimestamp;
}

namespace {

bool same_device(const CameraSourceConfig& a, const CameraSourceConfig& b) {
  if (a.kind != b.kind) return false;
  return (!a.serial.empty() && a.serial == b.serial) ||
         (!a.user_id.empty() && a.user_id == b.user_id) ||
         (!a.address.empty() && a.address == b.address);
}

AravisRigConfig from_root(const YAML::Node& root, const std::string& source) {
  if (!root || !root.IsMap()) throw config::ConfigError(source + ": top level must be a map");
  AravisRigConfig out;
  if (root["sync"]) config::load_node(root["sync"], source + " (sync)", out.sync);
  const YAML::Node left = root["left"];
  const YAML::Node right = root["right"];
  if (!left || !left.IsMap() || !left["source"]) {
    throw config::ConfigError(source +
                              ": left camera has no 'source' (e.g. left: {..., source: {kind: "
                              "gige, serial: \"LEFT01\"}}); a live rig must name its cameras");
  }
  config::load_node(left["source"], source + " (left.source)", out.left);
  const bool right_named = right && right.IsMap() && right["source"];
  if (out.sync.mode == SyncMode::kSideBySide) {
    if (right_named) {
      throw config::ConfigError(source +
                                ": sync.mode side_by_side uses one camera (left.source); remove "
                                "right.source or choose another sync mode");
    }
    return out;
  }
  if (!right_named) {
    throw config::ConfigError(source +
                              ": right camera has no 'source'; name it, or set sync.mode: "
                              "side_by_side for a single side-by-side camera");
  }
  CameraSourceConfig r;
  config::load_node(right["source"], source + " (right.source)", r);
  if (same_device(out.left, r)) {
    throw config::ConfigError(source + ": left and right cameras name the same device (left " +
                              out.left.identity() + ", right " + r.identity() +
                              "); give each camera its own serial or address");
  }
  out.right = r;
  return out;
}

}  // namespace

AravisRigConfig load_aravis_rig(const std::filesystem::path& rig_yaml) {
  return from_root(config::read_yaml_file(rig_yaml), rig_yaml.string());
}

AravisRigConfig parse_aravis_rig(const std::string& yaml_text, const std::string& source) {
  return from_root(config::parse_yaml(yaml_text, source), source);
}

}  // namespace hmc::drivers
