// The pan-tilt unit seen by the tracker: absolute and relative moves, speeds, the measured
// state with host timestamps, limits, and where the head was at a given capture time.
//
// Units: radians and radians per second at this API (positive pan turns the head towards +x
// of the camera, i.e. right in the image; positive tilt turns it up, see model/calibration.h);
// times are host CLOCK_MONOTONIC nanoseconds (core/clock.h).
// Thread-safety: every method may be called from any thread; command() never blocks on the
// device (commands are queued and the newest command of a kind wins).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>

namespace hmc::drivers {

/// Limits as read from the device at start-up.
struct PanTiltLimits {
  double pan_min_rad = 0.0;           ///< rad
  double pan_max_rad = 0.0;           ///< rad
  double tilt_min_rad = 0.0;          ///< rad
  double tilt_max_rad = 0.0;          ///< rad
  double pan_speed_min_rad_s = 0.0;   ///< lowest commandable pan speed, rad/s
  double pan_speed_max_rad_s = 0.0;   ///< highest commandable pan speed, rad/s
  double tilt_speed_min_rad_s = 0.0;  ///< rad/s
  double tilt_speed_max_rad_s = 0.0;  ///< rad/s
  double pan_resolution_rad = 0.0;    ///< one pan step, rad
  double tilt_resolution_rad = 0.0;   ///< one tilt step, rad

  bool contains(double pan_rad, double tilt_rad) const {
    return pan_rad >= pan_min_rad && pan_rad <= pan_max_rad && tilt_rad >= tilt_min_rad &&
           tilt_rad <= tilt_max_rad;
  }
};

/// The latest known state of the unit.
struct PanTiltState {
  bool connected = false;         ///< the port is open and the unit answered its start-up
  bool valid = false;             ///< a measured position exists
  int64_t t_ns = 0;               ///< host time the measured position refers to, ns
  double pan_rad = 0.0;           ///< measured pan, rad
  double tilt_rad = 0.0;          ///< measured tilt, rad
  double pan_target_rad = 0.0;    ///< last position command sent, rad
  double tilt_target_rad = 0.0;   ///< rad
  double pan_speed_rad_s = 0.0;   ///< commanded pan speed, rad/s
  double tilt_speed_rad_s = 0.0;  ///< commanded tilt speed, rad/s
  uint64_t measurements = 0;      ///< positions measured so far
};

/// One measured position (each axis interpolated to `t_ns`).
struct PanTiltSample {
  int64_t t_ns = 0;       ///< host time, ns
  double pan_rad = 0.0;   ///< rad
  double tilt_rad = 0.0;  ///< rad
};

/// Counters, monotonic over the driver's life.
struct PanTiltStats {
  uint64_t commands_queued = 0;      ///< accepted by command()
  uint64_t commands_superseded = 0;  ///< replaced in the queue by a newer command
  uint64_t commands_refused = 0;     ///< refused before sending (beyond limits, not ready)
  uint64_t commands_sent = 0;        ///< protocol commands written to the device
  uint64_t commands_failed = 0;      ///< queued commands that did not complete
  uint64_t timeouts = 0;             ///< replies that did not arrive in time
  uint64_t retries = 0;              ///< protocol commands sent again after a timeout
  uint64_t error_replies = 0;        ///< "! message" replies
  uint64_t garbage_bytes = 0;        ///< bytes that were not part of a reply (resynchronised)
  uint64_t limit_hits = 0;           ///< asynchronous "!P" / "!T" limit notifications
  uint64_t resets_seen = 0;          ///< banners / resets noticed (the unit re-initialised)
  uint64_t disconnects = 0;          ///< times the port was lost or given up
  uint64_t reopens = 0;              ///< successful re-initialisations after a disconnect
  uint64_t polls = 0;                ///< position measurements taken
};

/// What command() did with a command.
enum class CommandResult {
  kQueued,    ///< accepted; the worker sends it soon
  kRefused,   ///< beyond the unit's limits (or not a finite number); nothing was sent
  kNotReady,  ///< the limits are not known yet (never connected)
};

/// A command for the unit. Relative moves are relative to the last commanded target.
struct PanTiltCommand {
  enum class Kind { kMoveTo, kMoveBy, kSpeed, kAcceleration, kHalt, kReset };
  Kind kind = Kind::kMoveTo;
  double pan = 0.0;   ///< rad (kMoveTo, kMoveBy), rad/s (kSpeed), rad/s^2 (kAcceleration)
  double tilt = 0.0;  ///< same units as pan

  static PanTiltCommand move_to(double pan_rad, double tilt_rad) {
    return {Kind::kMoveTo, pan_rad, tilt_rad};
  }
  static PanTiltCommand move_by(double dpan_rad, double dtilt_rad) {
    return {Kind::kMoveBy, dpan_rad, dtilt_rad};
  }
  static PanTiltCommand speed(double pan_rad_s, double tilt_rad_s) {
    return {Kind::kSpeed, pan_rad_s, tilt_rad_s};
  }
  static PanTiltCommand acceleration(double pan_rad_s2, double tilt_rad_s2) {
    return {Kind::kAcceleration, pan_rad_s2, tilt_rad_s2};
  }
  static PanTiltCommand halt() { return {Kind::kHalt, 0.0, 0.0}; }
  static PanTiltCommand reset() { return {Kind::kReset, 0.0, 0.0}; }
};

class PanTilt {
 public:
  virtual ~PanTilt() = default;

  /// Queues a command; never blocks on the device.
  virtual CommandResult command(const PanTiltCommand& cmd) = 0;
  CommandResult move_to(double pan_rad, double tilt_rad) {
    return command(PanTiltCommand::move_to(pan_rad, tilt_rad));
  }
  CommandResult move_by(double dpan_rad, double dtilt_rad) {
    return command(PanTiltCommand::move_by(dpan_rad, dtilt_rad));
  }
  CommandResult set_speed(double pan_rad_s, double tilt_rad_s) {
    return command(PanTiltCommand::speed(pan_rad_s, tilt_rad_s));
  }

  virtual PanTiltState state() const = 0;
  virtual PanTiltLimits limits() const = 0;
  virtual PanTiltStats stats() const = 0;

  /// Pan and tilt at host time `t_ns`, interpolated in the history of measured positions
  /// (held at the oldest / newest measurement outside it). Empty before the first measurement.
  virtual std::optional<PanTiltSample> pan_tilt_at(int64_t t_ns) const = 0;

  /// Blocks until `pred(state, stats)` holds or the timeout passes; returns whether it held.
  /// `pred` is evaluated whenever the state changes (for tools and tests, not the graph), under
  /// the driver's lock: it must not call back into the driver.
  virtual bool wait_for(const std::function<bool(const PanTiltState&, const PanTiltStats&)>& pred,
                        std::chrono::milliseconds timeout) const = 0;

  /// Blocks until the queue is empty and the worker idle, or the timeout passes.
  virtual bool wait_idle(std::chrono::milliseconds timeout) const = 0;
};

}  // namespace hmc::drivers
