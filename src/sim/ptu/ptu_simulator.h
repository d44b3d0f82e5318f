// A protocol-faithful PTU-D46 simulator on a pseudo-terminal, for tests, hmc-ptu-sim and the
// fake rig (which renders the synthetic world from angles()).
//
// The unit listens on the slave side of a pty (posix_openpt); a driver opens port_path() (the
// stable symlink when link_path is set, which survives unplug()/replug()). It speaks the ASCII
// protocol: tokens ended by space / CR / LF, case-insensitive; replies `*`, `* <value>` or
// `! <message>` ended by CR LF; echo (EE/ED) and verbose/terse feedback (FV/FT); PP/TP, PO/TO,
// PS/TS, PA/TA, PU/TU, PL/TL, PN/PX/TN/TX, PR/TR, PD/TD, A, H/HP/HT, R, L/LE/LD, DS/DR/DF, C/CI,
// CV, I/S, V, E, F; position units of resolution_arcsec arc-seconds; trapezoidal motion at the
// commanded speed and acceleration. With limits disabled an axis runs into its hard stop and
// the unit reports `!P` / `!T`; R (and power_cycle()) prints a banner, runs both axes to
// their stops (`!T!T!P!P`) and answers `*`; input that arrives meanwhile (or while `A` waits
// for a move) is held and executed afterwards.
//
// Time comes from an injectable host clock (monotonic by default) and runs time_scale times
// faster inside the unit, so tests need not wait for slow moves and resets. While an axis
// moves, the serving thread integrates the motion every few milliseconds (to report hard stops
// and finish `A`); otherwise it sleeps in poll(2) until input, due output or the reset's end.
// With an injected clock that jumps, call poke() so the thread looks at it.
//
// Fault injection: reply delay, dropped output bytes, injected raw output (garbage), silence,
// unplug (the pty closes, the link disappears) and replug (a new pty behind the same link).
//
// Thread-safety: all public methods are safe from any thread; one internal thread serves the
// pty.
#pragma once

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "core/config.h"

namespace hmc::sim {

struct PtuSimConfig {
  /// Stable symlink to the pty slave, recreated on replug; empty for none (path).
  std::string link_path;
  /// Size of one position step, arc-seconds.
  double resolution_arcsec = 185.1428;
  /// Soft position limits, positions.
  int pan_min = -3090;
  int pan_max = 3090;
  int tilt_min = -907;
  int tilt_max = 604;
  /// How far past the soft limits the hard stops are, positions.
  int hard_stop_margin = 60;
  /// Power-up speed, positions/s.
  int speed = 1000;
  /// Power-up acceleration, positions/s^2.
  int acceleration = 2000;
  /// Power-up upper speed limit (PU), positions/s.
  int speed_upper = 2902;
  /// Power-up lower speed limit (PL), positions/s.
  int speed_lower = 0;
  /// Largest acceleration the unit accepts, positions/s^2.
  int acceleration_max = 100000;
  /// How long a reset (R) takes before the final '*', s.
  double reset_duration_s = 0.2;
  /// Print the banner and run the reset when the simulator starts (as at power-up).
  bool reset_on_start = false;
  /// Unit seconds per host second: motion and resets run this much faster (factor).
  double time_scale = 1.0;
  /// Start-up banner line.
  std::string banner =
      "PTU-D46 Pan-Tilt Controller v2.14.1 (hmc simulator), (C)1988-2010 FLIR Systems, Inc., "
      "All Rights Reserved";

  template <typename Archive>
  void serialize(Archive& a) {
    a("link_path", link_path);
    a("resolution_arcsec", resolution_arcsec, config::Range{1.0, 3600.0});
    a("pan_min", pan_min, config::Range{-100000, 0});
    a("pan_max", pan_max, config::Range{0, 100000});
    a("tilt_min", tilt_min, config::Range{-100000, 0});
    a("tilt_max", tilt_max, config::Range{0, 100000});
    a("hard_stop_margin", hard_stop_margin, config::Range{1, 10000});
    a("speed", speed, config::Range{1, 100000});
    a("acceleration", acceleration, config::Range{1, 1000000});
    a("speed_upper", speed_upper, config::Range{1, 100000});
    a("speed_lower", speed_lower, config::Range{0, 100000});
    a("acceleration_max", acceleration_max, config::Range{1, 10000000});
    a("reset_duration_s", reset_duration_s, config::Range{0.0, 60.0});
    a("reset_on_start", reset_on_start);
    a("time_scale", time_scale, config::Range{0.01, 1000.0});
    a("banner", banner);
  }
  /// Throws config::ConfigError when speed is outside [speed_lower, speed_upper] or
  /// acceleration exceeds acceleration_max.
  void validate() const;
};

/// One axis of the simulated unit, in positions. Exposed for tests of the motion law.
struct SimAxis {
  double position = 0.0;     ///< positions
  double velocity = 0.0;     ///< positions/s
  long target = 0;           ///< positions
  long speed = 1000;         ///< positions/s
  long acceleration = 2000;  ///< positions/s^2
  long hard_min = -3150;     ///< positions
  long hard_max = 3150;      ///< positions

  bool moving() const;
  /// Advances `dt_s` seconds along a trapezoidal profile towards target. Returns true if the
  /// axis ran into a hard stop (it stops there).
  bool step(double dt_s);
};

/// The simulated angles, for the host program.
struct SimAngles {
  int64_t t_ns = 0;       ///< host monotonic time, ns
  double pan_rad = 0.0;   ///< rad
  double tilt_rad = 0.0;  ///< rad
  long pan_pos = 0;       ///< positions
  long tilt_pos = 0;      ///< positions
  bool moving = false;
};

struct SimCounters {
  uint64_t bytes_in = 0;
  uint64_t bytes_out = 0;
  uint64_t bytes_dropped = 0;
  uint64_t commands = 0;       ///< tokens executed
  uint64_t error_replies = 0;  ///< "! ..." replies
  uint64_t resets = 0;
  uint64_t limit_hits = 0;  ///< "!P" / "!T" sent for hard stops
  uint64_t opens = 0;       ///< ptys opened (1 + replugs)
};

/// The slave side's line settings as the driver left them.
struct SimLineSettings {
  int baud = 0;  ///< bit/s
  int data_bits = 0;
  char parity = 'N';  ///< N, E, O
  int stop_bits = 0;
  bool raw = false;  ///< no canonical mode, no echo by the tty itself
};

class PtuSimulator {
 public:
  /// Host time source, ns; must be monotonic.
  using Clock = std::function<int64_t()>;

  /// Opens the pty (and the link), then starts serving. Throws std::runtime_error if the pty
  /// or the link cannot be created (naming the path and the reason), config::ConfigError for
  /// an invalid config. An empty clock means core/clock.h's monotonic_now_ns.
  explicit PtuSimulator(const PtuSimConfig& config = {}, Clock clock = {});
  ~PtuSimulator();
  PtuSimulator(const PtuSimulator&) = delete;
  PtuSimulator& operator=(const PtuSimulator&) = delete;

  /// The pty slave, e.g. /dev/pts/3 (changes on replug).
  std::string slave_path() const;
  /// What a driver should open: link_path if set, else slave_path().
  std::string port_path() const;

  /// The unit's angles now (advances the motion to the clock first).
  SimAngles angles();
  SimCounters counters() const;
  SimLineSettings line_settings() const;
  /// One axis as it is now: 0 pan, 1 tilt (speed and acceleration as last commanded).
  SimAxis axis(int index);
  double resolution_rad() const;
  bool echo_enabled() const;
  bool terse_feedback() const;

  /// Delays every reply by `delay_ms` from when it was due.
  void set_reply_delay_ms(int delay_ms);
  /// Loses the next `n` bytes the unit sends.
  void drop_output_bytes(int n);
  /// Sends raw bytes as if from the unit (garbage, unsolicited text).
  void inject_output(const std::string& bytes);
  /// Stops answering (input is read and ignored) until set_silent(false).
  void set_silent(bool silent);
  /// Closes the pty and removes the link, as a USB-serial adapter unplugged.
  void unplug();
  /// Opens a new pty and points the link at it; with `power_cycle` the unit also restarts
  /// (banner, reset, saved defaults).
  void replug(bool power_cycle = false);
  /// Restarts the unit in place: restores saved defaults, prints the banner and resets.
  void power_cycle();

  /// Blocks until `pred(angles)` holds or the timeout passes (for tests and tools).
  bool wait_for_angles(const std::function<bool(const SimAngles&)>& pred, int timeout_ms);

  /// Makes the serving thread look at the clock now (after an injected clock jumped).
  void poke();

 private:
  /// What DS saves, DR / DF restore and a power cycle starts from.
  struct Settings {
    bool echo = true;
    bool terse = false;
    bool limits_enabled = true;
    bool slaved = false;
    bool velocity_mode = false;             ///< CV (pure velocity) instead of CI (independent)
    std::array<long, 2> speed{1000, 1000};  ///< positions/s
    std::array<long, 2> acceleration{2000, 2000};  ///< positions/s^2
    std::array<long, 2> upper{2902, 2902};         ///< positions/s
    std::array<long, 2> lower{0, 0};               ///< positions/s
  };
  struct Output {
    int64_t due_ns;  ///< host time, ns
    std::string bytes;
  };

  void open_pty_locked();
  void close_pty_locked();
  void run();
  int64_t unit_now_ns_locked() const;
  void advance_locked(int64_t unit_now_ns);
  SimAngles angles_locked() const;
  void feed_locked(std::string_view data);
  void execute_locked(const std::string& token);
  std::string execute_axis_locked(int axis, char sub, bool has_value, long value);
  void reply_locked(const std::string& text);
  void send_locked(std::string bytes);
  void flush_output_locked(int64_t host_now_ns);
  void start_reset_locked(bool power_cycle);
  void finish_reset_locked();
  void release_pending_locked();
  void apply_settings_locked(const Settings& s);
  Settings current_settings_locked() const;
  Settings factory_settings() const;
  int poll_timeout_ms_locked(int64_t host_now_ns) const;
  void wake() const;

  const PtuSimConfig config_;
  const double res_rad_;
  const Clock clock_;
  const int64_t clock_origin_ns_;  ///< host time when the unit started, ns

  mutable std::mutex mu_;
  std::condition_variable angles_cv_;
  int master_fd_ = -1;
  int slave_keep_fd_ = -1;  ///< held open so the master does not see a hang-up between opens
  std::string slave_path_;
  int wake_pipe_[2] = {-1, -1};

  std::array<SimAxis, 2> axes_;  ///< [0] pan, [1] tilt
  int64_t sim_t_ns_ = 0;         ///< unit time the axes were last advanced to, ns
  Settings settings_;
  Settings saved_;
  std::array<long, 2> limit_min_{};  ///< soft limits, positions
  std::array<long, 2> limit_max_{};
  std::string token_;
  std::string pending_input_;  ///< input held while 'A' waits for motion or a reset runs
  bool awaiting_ = false;
  bool resetting_ = false;
  int64_t reset_done_ns_ = 0;  ///< unit time, ns
  std::array<long, 2> slaved_target_{};
  bool slaved_pending_ = false;

  std::deque<Output> out_;
  bool output_blocked_ = false;  ///< the pty would not take more output
  int delay_ms_ = 0;
  int drop_bytes_ = 0;
  bool silent_ = false;
  SimCounters counters_;

  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace hmc::sim
