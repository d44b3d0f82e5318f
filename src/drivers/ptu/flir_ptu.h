// FlirPtu: the FLIR / Directed Perception PTU-D46 / E46 over a serial line (termios).
//
// Start-up: opens the port (9600 8N1 by default), waits for any banner to end, switches echo
// off (ED), terse feedback (FT), independent control (CI) and immediate execution (I), then
// reads the resolution (PR, TR; arc-seconds per position), the position limits (PN, PX, TN,
// TX), the speed limits (PL, PU, TL, TU) and the speeds (PS, TS).
//
// Running: one worker thread owns the port. command() converts radians to positions, refuses
// anything beyond the limits before it is sent, and queues it (bounded; a newer command of
// the same kind replaces a queued one, the oldest is dropped when full), so callers never
// wait for the device. While idle the worker measures the position (PP, TP) every
// poll_period_ms into a timestamped history, which pan_tilt_at() interpolates.
//
// Robustness: a reply that does not come within reply_timeout_ms is asked for again
// (retries); bytes that are not a reply (garbage, a banner, stale or echoed text) are skipped
// and counted; a banner or echo seen mid-session means the unit reset, and it is initialised
// again; a port that hangs up (USB-serial unplug) or a unit that stops answering is closed and
// reopened every reopen_period_ms until it comes back. All of it is counted in stats().
//
// Thread-safety: all public methods are safe from any thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "drivers/ptu/pan_tilt.h"
#include "drivers/ptu/position_history.h"
#include "drivers/ptu/ptu_config.h"

namespace hmc::drivers {

class SerialPort;

class FlirPtu final : public PanTilt {
 public:
  /// Opens and initialises the unit, then starts the worker. Throws std::runtime_error naming
  /// the port and what to check when the port cannot be opened or the unit does not answer;
  /// config::ConfigError for an invalid config.
  explicit FlirPtu(const PtuConfig& config);
  ~FlirPtu() override;
  FlirPtu(const FlirPtu&) = delete;
  FlirPtu& operator=(const FlirPtu&) = delete;

  CommandResult command(const PanTiltCommand& cmd) override;
  PanTiltState state() const override;
  PanTiltLimits limits() const override;
  PanTiltStats stats() const override;
  std::optional<PanTiltSample> pan_tilt_at(int64_t t_ns) const override;
  bool wait_for(const std::function<bool(const PanTiltState&, const PanTiltStats&)>& pred,
                std::chrono::milliseconds timeout) const override;
  bool wait_idle(std::chrono::milliseconds timeout) const override;

  const PtuConfig& config() const { return config_; }

 private:
  /// A queued command in device units (positions, positions/s, positions/s^2).
  struct Queued {
    PanTiltCommand::Kind kind;
    long pan;
    long tilt;
  };
  /// Limits and resolution in device units, read at start-up.
  struct Device {
    double pan_res_rad = 0.0;
    double tilt_res_rad = 0.0;
    long pan_min = 0, pan_max = 0, tilt_min = 0, tilt_max = 0;
    long pan_speed_min = 0, pan_speed_max = 0, tilt_speed_min = 0, tilt_speed_max = 0;
  };
  enum class Expect { kAck, kValue };
  struct Answer {
    bool ok = false;          ///< false: the unit replied "! text"
    std::string text;         ///< value or error message
    int64_t t_sample_ns = 0;  ///< best estimate of when the unit acted on the command
  };

  void run();
  void connect();
  void initialise();
  void disconnect(const std::string& why);
  void execute(const Queued& q);
  void measure();
  void reset_unit();
  Answer exchange(std::string_view cmd, Expect expect);
  Answer exchange_ok(std::string_view cmd, Expect expect);
  long query_long(std::string_view cmd);
  double query_double(std::string_view cmd);
  bool read_line(std::string& line, int64_t deadline_ns);
  void drain_until_quiet(int quiet_ms, int max_ms);
  void account(const std::string& line_or_bytes, bool complete_line, std::string_view sent);
  void bump(uint64_t PanTiltStats::*counter, uint64_t n = 1);
  void push_locked(const Queued& q);

  const PtuConfig config_;

  // Worker-only (and the constructor, before the worker starts).
  std::unique_ptr<SerialPort> port_;
  std::string rx_;
  bool needs_init_ = false;
  int consecutive_failures_ = 0;
  int64_t next_poll_ns_ = 0;

  // Shared, guarded by mu_.
  mutable std::mutex mu_;
  std::condition_variable work_cv_;
  mutable std::condition_variable state_cv_;
  std::vector<Queued> queue_;  ///< reserved to queue_capacity: command() never allocates
  bool busy_ = false;
  bool limits_known_ = false;
  Device device_;
  PanTiltLimits limits_;
  PanTiltState state_;
  PanTiltStats stats_;
  PositionHistory history_;
  long target_pan_ = 0;   ///< last accepted pan target, positions
  long target_tilt_ = 0;  ///< last accepted tilt target, positions

  std::atomic<bool> stop_{false};
  std::thread worker_;
};

}  // namespace hmc::drivers
