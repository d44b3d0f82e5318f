// Configuration of live Aravis cameras, read from the `source:` key of each camera in a live
// rig.yaml and from its top-level `sync:` key (DESIGN.md, "Recording format"):
//
//   left:  {width: 640, ..., source: {kind: gige, serial: "LEFT01", pixel_format: RGB8}}
//   right: {width: 640, ..., source: {kind: gige, address: 127.0.0.2}}
//   sync:  {mode: timestamp, tolerance_ms: 5}   # or software_trigger, hardware_trigger,
//                                                # side_by_side (one camera, left.source only)
//
// Thread-safety: plain value types; the functions are reentrant.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "core/config.h"

namespace hmc::drivers {

enum class CameraKind { kGige, kUsb3 };
inline constexpr std::array<config::EnumName<CameraKind>, 2> kCameraKindNames{{
    {"gige", CameraKind::kGige},
    {"usb3", CameraKind::kUsb3},
}};

enum class ResendPolicy { kNever, kAlways };
inline constexpr std::array<config::EnumName<ResendPolicy>, 2> kResendPolicyNames{{
    {"never", ResendPolicy::kNever},
    {"always", ResendPolicy::kAlways},
}};

enum class TriggerMode { kFreeRun, kSoftware, kHardware };
inline constexpr std::array<config::EnumName<TriggerMode>, 3> kTriggerModeNames{{
    {"free_run", TriggerMode::kFreeRun},
    {"software", TriggerMode::kSoftware},
    {"hardware", TriggerMode::kHardware},
}};

/// One camera of a live rig (`left.source` / `right.source`). At least one of serial, user_id
/// or address names the device; when several are given they must all match.
struct CameraSourceConfig {
  /// Transport: gige (GigE Vision) or usb3 (USB3 Vision).
  CameraKind kind = CameraKind::kGige;
  /// Device serial number as reported by discovery (hmc-devices lists them).
  std::string serial;
  /// User-defined name stored in the camera (GenICam DeviceUserID).
  std::string user_id;
  /// IPv4 address of a GigE camera, e.g. 192.168.1.20.
  std::string address;
  /// GenICam pixel format: Mono8, BayerRG8, BayerGB8, BayerGR8, BayerBG8, RGB8 or BGR8; empty
  /// keeps the camera's current format (which must be one of these). Converted to BGR8.
  std::string pixel_format;
  /// Region of interest offset, px (on the binned sensor).
  int offset_x = 0;
  int offset_y = 0;
  /// Region of interest size, px; 0 takes the calibrated image size (twice the width for a
  /// side-by-side camera).
  int width = 0;
  int height = 0;
  /// Binning factor, both axes, unitless (1 = none).
  int binning = 1;
  /// Exposure time, us; absent keeps the camera's setting.
  std::optional<double> exposure_us;
  /// Analogue gain, dB; absent keeps the camera's setting.
  std::optional<double> gain_db;
  /// Hardware trigger input line, used when sync.mode is hardware_trigger (GenICam name).
  std::string trigger_line = "Line0";
  /// GigE stream packet size, bytes; 0 negotiates the largest size the path carries.
  int packet_size = 0;
  /// GigE inter-packet delay, ns (spreads a frame's packets to ease switch buffers).
  int64_t packet_delay_ns = 0;
  /// GigE packet resend policy: never or always (ask the camera to resend missing packets).
  ResendPolicy resend = ResendPolicy::kAlways;
  /// GigE receive socket buffer, bytes; 0 sizes it automatically from the payload.
  int socket_buffer_bytes = 0;
  /// GigE: receive through a raw packet socket instead of a UDP socket. Cheaper at high data
  /// rates, but Aravis 0.8 opens it unfiltered, so a stream opened while another camera on
  /// the same interface streams can take that camera's frame numbers and then discard its own
  /// frames as late for a long time; keep it off unless each camera has its own interface.
  bool packet_socket = false;
  /// Stream buffers preallocated and queued to the camera, count.
  int buffers = 8;

  template <typename Archive>
  void serialize(Archive& a) {
    a("kind", kind, kCameraKindNames);
    a("serial", serial);
    a("user_id", user_id);
    a("address", address);
    a("pixel_format", pixel_format);
    a("offset_x", offset_x, config::Range{0, 65535});
    a("offset_y", offset_y, config::Range{0, 65535});
    a("width", width, config::Range{0, 65535});
    a("height", height, config::Range{0, 65535});
    a("binning", binning, config::Range{1, 16});
    a("exposure_us", exposure_us);
    a("gain_db", gain_db);
    a("trigger_line", trigger_line);
    a("packet_size", packet_size, config::Range{0, 65535});
    a("packet_delay_ns", packet_delay_ns, config::Range{0, 1e9});
    a("resend", resend, kResendPolicyNames);
    a("socket_buffer_bytes", socket_buffer_bytes, config::Range{0, 1 << 30});
    a("packet_socket", packet_socket);
    a("buffers", buffers, config::Range{2, 256});
  }
  void validate() const;

  /// "serial 'LEFT01'", "address 127.0.0.2", ... for messages.
  std::string identity() const;
};

enum class SyncMode { kTimestamp, kSoftwareTrigger, kHardwareTrigger, kSideBySide };
inline constexpr std::array<config::EnumName<SyncMode>, 4> kSyncModeNames{{
    {"timestamp", SyncMode::kTimestamp},
    {"software_trigger", SyncMode::kSoftwareTrigger},
    {"hardware_trigger", SyncMode::kHardwareTrigger},
    {"side_by_side", SyncMode::kSideBySide},
}};

enum class PairBy { kAuto, kTimestamp, kTriggerId };
inline constexpr std::array<config::EnumName<PairBy>, 3> kPairByNames{{
    {"auto", PairBy::kAuto},
    {"timestamp", PairBy::kTimestamp},
    {"trigger_id", PairBy::kTriggerId},
}};

enum class PairClock { kHost, kDevice };
inline constexpr std::array<config::EnumName<PairClock>, 2> kPairClockNames{{
    {"host", PairClock::kHost},
    {"device", PairClock::kDevice},
}};

/// How the two cameras are synchronised and paired (`sync:` in a live rig.yaml).
struct SyncConfig {
  /// timestamp: both cameras free-run and frames are paired by exposure time;
  /// software_trigger: the driver triggers both at frame_rate_hz; hardware_trigger: an external
  /// line triggers both; side_by_side: one camera whose image holds left | right.
  SyncMode mode = SyncMode::kTimestamp;
  /// Pairing rule: auto (trigger_id when triggered, else timestamp), timestamp or trigger_id
  /// (consecutive frame ids after a first pair matched by time).
  PairBy pair_by = PairBy::kAuto;
  /// Largest left/right exposure-time difference of a pair, ms.
  double tolerance_ms = 5.0;
  /// Clock that timestamp pairing compares: host (each camera's clock mapped to host
  /// monotonic time through frame arrival times; any cameras) or device (the raw device
  /// timestamps, for cameras whose clocks are synchronised, e.g. by PTP).
  PairClock pair_clock = PairClock::kHost;
  /// Free-run frame rate and software trigger rate, Hz.
  double frame_rate_hz = 30.0;
  /// A camera with no complete frame for this long is declared lost and reopened, ms (with a
  /// hardware trigger, a pause of the trigger longer than this also counts as lost).
  int lost_timeout_ms = 500;
  /// Interval between attempts to reopen a lost camera, ms.
  int reopen_interval_ms = 500;
  /// Frames kept per camera while waiting for a partner, count (older ones are dropped).
  int queue_depth = 4;

  template <typename Archive>
  void serialize(Archive& a) {
    a("mode", mode, kSyncModeNames);
    a("pair_by", pair_by, kPairByNames);
    a("tolerance_ms", tolerance_ms, config::Range{0.0, 1000.0});
    a("pair_clock", pair_clock, kPairClockNames);
    a("frame_rate_hz", frame_rate_hz, config::Range{0.1, 1000.0});
    a("lost_timeout_ms", lost_timeout_ms, config::Range{50, 600000});
    a("reopen_interval_ms", reopen_interval_ms, config::Range{10, 600000});
    a("queue_depth", queue_depth, config::Range{2, 64});
  }

  void validate() const;

  /// The pairing rule after resolving auto.
  PairBy effective_pair_by() const;
};

/// The live part of a rig.yaml.
struct AravisRigConfig {
  CameraSourceConfig left;
  std::optional<CameraSourceConfig> right;  ///< absent for side_by_side
  SyncConfig sync;
};

/// Reads `left.source`, `right.source` and `sync` from a live rig.yaml (calibration keys are
/// read by model::load_stereo_calibration). Throws config::ConfigError naming the file, the
/// camera and the key: a missing source, both cameras naming the same device, a bad value.
AravisRigConfig load_aravis_rig(const std::filesystem::path& rig_yaml);
AravisRigConfig parse_aravis_rig(const std::string& yaml_text, const std::string& source);

}  // namespace hmc::drivers
