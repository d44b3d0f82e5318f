#include "sim/ptu/ptu_simulator.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "core/clock.h"

namespace hmc::sim {
namespace {

constexpr double kArcsecToRad = 3.14159265358979323846 / (180.0 * 3600.0);
constexpr int64_t kMs = 1'000'000;
/// Motion is integrated in steps of at most this much unit time.
constexpr double kMaxStepS = 0.001;
/// While an axis moves the thread looks at it this often (host time), to report hard stops
/// and finish 'A' promptly.
constexpr int kMotionTickMs = 5;
constexpr std::size_t kMaxTokenLength = 64;
constexpr std::size_t kMaxPendingInput = 4096;

std::string errno_text() { return std::strerror(errno); }

/// True when nothing is at `path` or it is a symlink to a pseudo-terminal (/dev/pts/N).
bool path_is_free_or_pty_link(const std::string& path) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::symlink_status(path, ec);
  if (ec || st.type() == std::filesystem::file_type::not_found) return true;
  if (st.type() != std::filesystem::file_type::symlink) return false;
  const std::filesystem::path target = std::filesystem::read_symlink(path, ec);
  return !ec && target.string().starts_with("/dev/pts/");
}

int from_speed(speed_t s) {
  switch (s) {
    case B300:
      return 300;
    case B600:
      return 600;
    case B1200:
      return 1200;
    case B2400:
      return 2400;
    case B4800:
      return 4800;
    case B9600:
      return 9600;
    case B19200:
      return 19200;
    case B38400:
      return 38400;
    case B57600:
      return 57600;
    case B115200:
      return 115200;
    case B230400:
      return 230400;
    default:
      return 0;
  }
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", v);
  return buf;
}

}  // namespace

void PtuSimConfig::validate() const {
  if (speed < speed_lower || speed > speed_upper) {
    throw config::ConfigError(
        "speed: " + std::to_string(speed) + " must lie within [speed_lower, " + "speed_upper] = [" +
        std::to_string(speed_lower) + ", " + std::to_string(speed_upper) + "]");
  }
  if (acceleration > acceleration_max) {
    throw config::ConfigError("acceleration: must not exceed acceleration_max (" +
                              std::to_string(acceleration_max) + ")");
  }
}

bool SimAxis::moving() const { return velocity != 0.0 || position != static_cast<double>(target); }

bool SimAxis::step(double dt_s) {
  const double a = static_cast<double>(std::max<long>(acceleration, 1));
  const double v_max = static_cast<double>(std::max<long>(speed, 0));
  const double goal = static_cast<double>(target);
  const double d = goal - position;
  // The fastest speed from which steps of a*dt of deceleration still stop at the target (the
  // discrete form of sqrt(2 a d), so the axis never overshoots).
  const double h = 0.5 * a * dt_s;
  const double v_wanted =
      std::copysign(std::min(v_max, std::sqrt(h * h + 2.0 * a * std::abs(d)) - h), d);
  velocity += std::clamp(v_wanted - velocity, -a * dt_s, a * dt_s);
  const bool towards = velocity * d > 0.0;
  if (d == 0.0 || (towards && std::abs(d) <= std::abs(velocity) * dt_s)) {
    position = goal;
    velocity = 0.0;
  } else {
    position += velocity * dt_s;
  }
  if (position > static_cast<double>(hard_max) || position < static_cast<double>(hard_min)) {
    position = std::clamp(position, static_cast<double>(hard_min), static_cast<double>(hard_max));
    velocity = 0.0;
    target = std::lround(position);
    return true;
  }
  return false;
}

PtuSimulator::PtuSimulator(const PtuSimConfig& config, Clock clock)
    : config_(config),
      res_rad_(config.resolution_arcsec * kArcsecToRad),
      clock_(clock ? std::move(clock) : Clock(&monotonic_now_ns)),
      clock_origin_ns_(clock_()) {
  try {
    config_.validate();
  } catch (const config::ConfigError& e) {
    throw config::ConfigError(std::string("PTU simulator: ") + e.what());
  }
  limit_min_ = {config_.pan_min, config_.tilt_min};
  limit_max_ = {config_.pan_max, config_.tilt_max};
  for (int i = 0; i < 2; ++i) {
    axes_[i].hard_min = limit_min_[i] - config_.hard_stop_margin;
    axes_[i].hard_max = limit_max_[i] + config_.hard_stop_margin;
  }
  saved_ = factory_settings();
  std::lock_guard lk(mu_);
  sim_t_ns_ = unit_now_ns_locked();
  apply_settings_locked(saved_);
  if (::pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) {
    throw std::runtime_error("PTU simulator: cannot create its wake-up pipe: " + errno_text());
  }
  try {
    open_pty_locked();
  } catch (...) {
    ::close(wake_pipe_[0]);
    ::close(wake_pipe_[1]);
    throw;
  }
  if (config_.reset_on_start) start_reset_locked(false);
  thread_ = std::thread([this] { run(); });
}

PtuSimulator::~PtuSimulator() {
  stop_ = true;
  wake();
  if (thread_.joinable()) thread_.join();
  std::lock_guard lk(mu_);
  close_pty_locked();
  ::close(wake_pipe_[0]);
  ::close(wake_pipe_[1]);
}

PtuSimulator::Settings PtuSimulator::factory_settings() const {
  Settings s;
  s.speed = {config_.speed, config_.speed};
  s.acceleration = {config_.acceleration, config_.acceleration};
  s.upper = {config_.speed_upper, config_.speed_upper};
  s.lower = {config_.speed_lower, config_.speed_lower};
  return s;
}

void PtuSimulator::apply_settings_locked(const Settings& s) {
  settings_ = s;
  for (int i = 0; i < 2; ++i) {
    axes_[i].speed = s.speed[i];
    axes_[i].acceleration = s.acceleration[i];
  }
}

PtuSimulator::Settings PtuSimulator::current_settings_locked() const {
  Settings s = settings_;
  for (int i = 0; i < 2; ++i) {
    s.speed[i] = axes_[i].speed;
    s.acceleration[i] = axes_[i].acceleration;
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// The pseudo-terminal.

void PtuSimulator::open_pty_locked() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master < 0) {
    throw std::runtime_error("PTU simulator: posix_openpt failed: " + errno_text() +
                             "; is /dev/pts mounted?");
  }
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0) {
    const std::string why = errno_text();
    ::close(master);
    throw std::runtime_error("PTU simulator: cannot unlock the pty: " + why);
  }
  char name[128];
  if (::ptsname_r(master, name, sizeof name) != 0) {
    const std::string why = errno_text();
    ::close(master);
    throw std::runtime_error("PTU simulator: ptsname failed: " + why);
  }
  const int keep = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (keep < 0) {
    const std::string why = errno_text();
    ::close(master);
    throw std::runtime_error(std::string("PTU simulator: cannot open ") + name + ": " + why);
  }
  // Raw until the driver sets its own mode: a cooked slave would echo the unit's output back.
  termios tio{};
  ::tcgetattr(keep, &tio);
  ::cfmakeraw(&tio);
  ::cfsetispeed(&tio, B9600);
  ::cfsetospeed(&tio, B9600);
  ::tcsetattr(keep, TCSANOW, &tio);
  if (!config_.link_path.empty()) {
    // Only a link to a pty (a simulator's, maybe stale) is ours to replace: --link keep.txt
    // must not turn the user's file into a symlink and delete it on exit.
    for (const std::string& path : {config_.link_path, config_.link_path + ".tmp"}) {
      if (path_is_free_or_pty_link(path)) continue;
      ::close(keep);
      ::close(master);
      throw std::runtime_error("PTU simulator: the link path " + path +
                               " already exists and is not a link to a pty; name a path that "
                               "does not exist (e.g. /tmp/ttyPTU) or remove it");
    }
    // Replace the link atomically so a driver never sees a half-made one.
    const std::string tmp = config_.link_path + ".tmp";
    ::unlink(tmp.c_str());
    if (::symlink(name, tmp.c_str()) != 0 ||
        ::rename(tmp.c_str(), config_.link_path.c_str()) != 0) {
      const std::string why = errno_text();
      ::close(keep);
      ::close(master);
      throw std::runtime_error("PTU simulator: cannot create the link " + config_.link_path +
                               " -> " + name + ": " + why + "; check that its directory exists");
    }
  }
  master_fd_ = master;
  slave_keep_fd_ = keep;
  slave_path_ = name;
  token_.clear();
  ++counters_.opens;
}

void PtuSimulator::close_pty_locked() {
  if (!config_.link_path.empty() && master_fd_ >= 0) ::unlink(config_.link_path.c_str());
  if (slave_keep_fd_ >= 0) ::close(slave_keep_fd_);
  if (master_fd_ >= 0) ::close(master_fd_);
  slave_keep_fd_ = -1;
  master_fd_ = -1;
  out_.clear();
  output_blocked_ = false;
}

void PtuSimulator::wake() const {
  const char c = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_pipe_[1], &c, 1);
}

void PtuSimulator::poke() { wake(); }

int64_t PtuSimulator::unit_now_ns_locked() const {
  const double elapsed = static_cast<double>(clock_() - clock_origin_ns_) * config_.time_scale;
  return clock_origin_ns_ + static_cast<int64_t>(elapsed);
}

int PtuSimulator::poll_timeout_ms_locked(int64_t host_now_ns) const {
  int64_t wait_ns = -1;
  auto consider = [&](int64_t ns) {
    ns = std::max<int64_t>(ns, 0);
    if (wait_ns < 0 || ns < wait_ns) wait_ns = ns;
  };
  if (!out_.empty() && !output_blocked_) consider(out_.front().due_ns - host_now_ns);
  if (axes_[0].moving() || axes_[1].moving()) consider(kMotionTickMs * kMs);
  if (resetting_) {
    consider(static_cast<int64_t>(static_cast<double>(reset_done_ns_ - unit_now_ns_locked()) /
                                  config_.time_scale));
  }
  if (wait_ns < 0) return -1;
  return static_cast<int>((wait_ns + kMs - 1) / kMs);
}

void PtuSimulator::run() {
  char buf[512];
  while (!stop_) {
    pollfd fds[2] = {{wake_pipe_[0], POLLIN, 0}, {-1, POLLIN, 0}};
    int timeout_ms;
    {
      std::lock_guard lk(mu_);
      fds[1].fd = master_fd_;
      if (output_blocked_) fds[1].events |= POLLOUT;
      timeout_ms = poll_timeout_ms_locked(clock_());
    }
    const int rc = ::poll(fds, fds[1].fd >= 0 ? 2 : 1, timeout_ms);
    if (rc < 0 && errno != EINTR) return;
    if (fds[0].revents & POLLIN) {
      while (::read(wake_pipe_[0], buf, sizeof buf) > 0) {
      }
    }
    std::lock_guard lk(mu_);
    if (stop_) break;
    advance_locked(unit_now_ns_locked());
    // Only read if the pty polled is still the current one (unplug may have swapped it).
    if (fds[1].fd >= 0 && fds[1].fd == master_fd_ && (fds[1].revents & POLLIN)) {
      const ssize_t n = ::read(master_fd_, buf, sizeof buf);
      if (n > 0) {
        counters_.bytes_in += static_cast<uint64_t>(n);
        if (!silent_) feed_locked(std::string_view(buf, static_cast<std::size_t>(n)));
      }
    }
    if (resetting_ && unit_now_ns_locked() >= reset_done_ns_) finish_reset_locked();
    if (awaiting_ && !axes_[0].moving() && !axes_[1].moving()) {
      awaiting_ = false;
      reply_locked("*");
      release_pending_locked();
    }
    flush_output_locked(clock_());
    angles_cv_.notify_all();
  }
}

// ---------------------------------------------------------------------------------------------
// Motion.

void PtuSimulator::advance_locked(int64_t unit_now_ns) {
  if (unit_now_ns <= sim_t_ns_) return;
  double left_s = static_cast<double>(unit_now_ns - sim_t_ns_) * 1e-9;
  sim_t_ns_ = unit_now_ns;
  while (left_s > 0.0 && (axes_[0].moving() || axes_[1].moving())) {
    const double dt = std::min(left_s, kMaxStepS);
    left_s -= dt;
    for (int i = 0; i < 2; ++i) {
      if (!axes_[i].moving()) continue;
      if (axes_[i].step(dt)) {
        // Only reachable with limits disabled: the unit says which axis hit its stop.
        ++counters_.limit_hits;
        send_locked(i == 0 ? "!P" : "!T");
      }
    }
  }
}

SimAngles PtuSimulator::angles_locked() const {
  SimAngles a;
  a.t_ns = clock_();
  a.pan_rad = axes_[0].position * res_rad_;
  a.tilt_rad = axes_[1].position * res_rad_;
  a.pan_pos = std::lround(axes_[0].position);
  a.tilt_pos = std::lround(axes_[1].position);
  a.moving = axes_[0].moving() || axes_[1].moving();
  return a;
}

void PtuSimulator::start_reset_locked(bool power_cycle) {
  if (power_cycle) {
    apply_settings_locked(saved_);
    settings_.slaved = false;
  }
  ++counters_.resets;
  token_.clear();
  awaiting_ = false;
  resetting_ = true;
  reset_done_ns_ = unit_now_ns_locked() + static_cast<int64_t>(config_.reset_duration_s * 1e9);
  send_locked(config_.banner + "\r\n");
  wake();
}

void PtuSimulator::finish_reset_locked() {
  resetting_ = false;
  // The reset calibration runs each axis into its stops and parks it at home.
  for (SimAxis& axis : axes_) {
    axis.position = 0.0;
    axis.velocity = 0.0;
    axis.target = 0;
  }
  send_locked("!T!T!P!P*\r\n");
  release_pending_locked();
}

void PtuSimulator::release_pending_locked() {
  if (pending_input_.empty()) return;
  const std::string held = std::move(pending_input_);
  pending_input_.clear();
  feed_locked(held);
}

// ---------------------------------------------------------------------------------------------
// The protocol.

void PtuSimulator::feed_locked(std::string_view data) {
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (awaiting_ || resetting_) {
      // The unit reads nothing more until the motion or the reset completes.
      const std::string_view rest = data.substr(i);
      pending_input_.append(
          rest.substr(0, kMaxPendingInput - std::min(kMaxPendingInput, pending_input_.size())));
      return;
    }
    const char c = data[i];
    if (settings_.echo) send_locked(std::string(1, c));
    if (c == ' ' || c == '\r' || c == '\n') {
      if (!token_.empty()) {
        const std::string token = std::move(token_);
        token_.clear();
        execute_locked(token);
      }
      continue;
    }
    if (token_.size() < kMaxTokenLength) {
      token_.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
    }
  }
}

void PtuSimulator::reply_locked(const std::string& text) {
  if (!text.empty() && text[0] == '!') ++counters_.error_replies;
  send_locked(text + "\r\n");
}

void PtuSimulator::send_locked(std::string bytes) {
  if (drop_bytes_ > 0) {
    const std::size_t n =
        std::min<std::size_t>(static_cast<std::size_t>(drop_bytes_), bytes.size());
    bytes.erase(0, n);
    drop_bytes_ -= static_cast<int>(n);
    counters_.bytes_dropped += n;
  }
  if (bytes.empty() || master_fd_ < 0) return;
  out_.push_back({clock_() + delay_ms_ * kMs, std::move(bytes)});
}

void PtuSimulator::flush_output_locked(int64_t host_now_ns) {
  output_blocked_ = false;
  while (!out_.empty() && out_.front().due_ns <= host_now_ns && master_fd_ >= 0) {
    Output& o = out_.front();
    const ssize_t n = ::write(master_fd_, o.bytes.data(), o.bytes.size());
    if (n <= 0) {
      // The pty buffer is full (nobody reads the slave): wait until it drains.
      output_blocked_ = true;
      break;
    }
    counters_.bytes_out += static_cast<uint64_t>(n);
    o.bytes.erase(0, static_cast<std::size_t>(n));
    if (o.bytes.empty()) out_.pop_front();
  }
}

void PtuSimulator::execute_locked(const std::string& token) {
  ++counters_.commands;
  const bool terse = settings_.terse;
  if (token[0] == 'P' || token[0] == 'T') {
    if (token.size() < 2) {
      reply_locked("! Illegal Command");
      return;
    }
    const int axis = token[0] == 'P' ? 0 : 1;
    const std::string_view arg = std::string_view(token).substr(2);
    long value = 0;
    bool has_value = false;
    if (!arg.empty()) {
      const char* first = arg.data() + (arg[0] == '+' ? 1 : 0);
      const auto [end, ec] = std::from_chars(first, arg.data() + arg.size(), value);
      if (ec != std::errc() || end != arg.data() + arg.size()) {
        reply_locked("! Illegal Argument");
        return;
      }
      has_value = true;
    }
    reply_locked(execute_axis_locked(axis, token[1], has_value, value));
    return;
  }
  auto halt = [&](int axis) {
    SimAxis& x = axes_[axis];
    const double a = static_cast<double>(std::max<long>(x.acceleration, 1));
    x.target = std::lround(x.position + x.velocity * std::abs(x.velocity) / (2.0 * a));
  };
  if (token == "A") {
    if (settings_.slaved && slaved_pending_) {
      axes_[0].target = slaved_target_[0];
      axes_[1].target = slaved_target_[1];
      slaved_pending_ = false;
    }
    awaiting_ = true;  // the '*' comes when both axes stand still (see run())
    wake();
  } else if (token == "H") {
    halt(0);
    halt(1);
    reply_locked("*");
  } else if (token == "HP" || token == "HT") {
    halt(token == "HP" ? 0 : 1);
    reply_locked("*");
  } else if (token == "R") {
    start_reset_locked(false);
  } else if (token == "L") {
    const bool on = settings_.limits_enabled;
    reply_locked(terse ? (on ? "* E" : "* D")
                       : (on ? "* Position limits enabled" : "* Position limits disabled"));
  } else if (token == "LE" || token == "LD") {
    settings_.limits_enabled = token == "LE";
    reply_locked("*");
  } else if (token == "DS") {
    saved_ = current_settings_locked();
    reply_locked("*");
  } else if (token == "DR" || token == "DF") {
    apply_settings_locked(token == "DR" ? saved_ : factory_settings());
    reply_locked("*");
  } else if (token == "ED" || token == "EE") {
    settings_.echo = token == "EE";
    reply_locked("*");
  } else if (token == "E") {
    reply_locked(settings_.echo ? "* Echoing ON" : "* Echoing OFF");
  } else if (token == "FT" || token == "FV") {
    settings_.terse = token == "FT";
    reply_locked("*");
  } else if (token == "F") {
    reply_locked(terse ? "* T" : "* Verbose feedback");
  } else if (token == "CI" || token == "CV") {
    settings_.velocity_mode = token == "CV";
    reply_locked("*");
  } else if (token == "C") {
    reply_locked(settings_.velocity_mode ? "* Pure velocity control mode"
                                         : "* Independent control mode");
  } else if (token == "I" || token == "S") {
    settings_.slaved = token == "S";
    reply_locked("*");
  } else if (token == "V") {
    reply_locked("* " + config_.banner);
  } else {
    reply_locked("! Illegal Command");
  }
}

std::string PtuSimulator::execute_axis_locked(int axis, char sub, bool has_value, long value) {
  const std::string name = axis == 0 ? "Pan" : "Tilt";
  const bool terse = settings_.terse;
  SimAxis& x = axes_[axis];
  auto answer = [&](const std::string& verbose_prefix, const std::string& number,
                    const std::string& verbose_suffix = "") {
    return terse ? "* " + number : "* " + verbose_prefix + number + verbose_suffix;
  };
  auto check_position = [&](long target) -> std::string {
    if (!settings_.limits_enabled) return "";
    if (target > limit_max_[axis]) {
      return "! Maximum allowable " + name + " position is " + std::to_string(limit_max_[axis]);
    }
    if (target < limit_min_[axis]) {
      return "! Minimum allowable " + name + " position is " + std::to_string(limit_min_[axis]);
    }
    return "";
  };
  auto move_to = [&](long target) -> std::string {
    const std::string refused = check_position(target);
    if (!refused.empty()) return refused;
    if (settings_.slaved) {
      slaved_target_[axis] = target;
      if (!slaved_pending_) slaved_target_[1 - axis] = axes_[1 - axis].target;
      slaved_pending_ = true;
    } else {
      x.target = target;
    }
    wake();
    return "*";
  };
  switch (sub) {
    case 'P':  // absolute position
      if (!has_value) {
        return answer("Current " + name + " position is ", std::to_string(std::lround(x.position)));
      }
      return move_to(value);
    case 'O':  // offset from the current position
      if (!has_value) {
        return answer("Target " + name + " position is ", std::to_string(x.target));
      }
      return move_to(std::lround(x.position) + value);
    case 'S': {  // speed
      if (!has_value) return answer("Target " + name + " speed is ", std::to_string(x.speed));
      const long magnitude = settings_.velocity_mode ? std::abs(value) : value;
      if (magnitude > settings_.upper[axis]) {
        return "! Maximum allowable " + name + " speed is " + std::to_string(settings_.upper[axis]);
      }
      if (magnitude < settings_.lower[axis]) {
        return "! Minimum allowable " + name + " speed is " + std::to_string(settings_.lower[axis]);
      }
      x.speed = magnitude;
      if (settings_.velocity_mode) {
        // Pure velocity: run towards the limit the sign points at (the hard stop without limits).
        const long stop = settings_.limits_enabled
                              ? (value >= 0 ? limit_max_[axis] : limit_min_[axis])
                              : (value >= 0 ? x.hard_max + 1 : x.hard_min - 1);
        x.target = value == 0 ? std::lround(x.position) : stop;
      }
      wake();
      return "*";
    }
    case 'A':  // acceleration
      if (!has_value) {
        return answer(name + " acceleration is ", std::to_string(x.acceleration),
                      " positions/sec^2");
      }
      if (value > config_.acceleration_max) {
        return "! Maximum allowable " + name + " acceleration is " +
               std::to_string(config_.acceleration_max);
      }
      if (value <= 0) return "! Illegal Argument";
      x.acceleration = value;
      return "*";
    case 'U':  // upper speed limit
      if (!has_value) {
        return answer("Maximum " + name + " speed is ", std::to_string(settings_.upper[axis]));
      }
      if (value <= settings_.lower[axis]) return "! Illegal Argument";
      settings_.upper[axis] = value;
      return "*";
    case 'L':  // lower speed limit
      if (!has_value) {
        return answer("Minimum " + name + " speed is ", std::to_string(settings_.lower[axis]));
      }
      if (value < 0 || value >= settings_.upper[axis]) return "! Illegal Argument";
      settings_.lower[axis] = value;
      return "*";
    case 'N':
      if (has_value) return "! Illegal Command";
      return answer("Minimum " + name + " position is ", std::to_string(limit_min_[axis]));
    case 'X':
      if (has_value) return "! Illegal Command";
      return answer("Maximum " + name + " position is ", std::to_string(limit_max_[axis]));
    case 'R':
      if (has_value) return "! Illegal Command";
      return answer("", format_number(config_.resolution_arcsec),
                    " seconds arc per " + name + " position");
    case 'D':
      if (has_value) return "! Illegal Command";
      return answer("Current " + name + " speed is ",
                    std::to_string(std::lround(std::abs(x.velocity))));
    default:
      return "! Illegal Command";
  }
}

// ---------------------------------------------------------------------------------------------
// Host side.

std::string PtuSimulator::slave_path() const {
  std::lock_guard lk(mu_);
  return slave_path_;
}

std::string PtuSimulator::port_path() const {
  if (!config_.link_path.empty()) return config_.link_path;
  return slave_path();
}

SimAngles PtuSimulator::angles() {
  std::lock_guard lk(mu_);
  advance_locked(unit_now_ns_locked());
  if (!out_.empty()) wake();  // a hard stop found here is reported by the serving thread
  return angles_locked();
}

SimAxis PtuSimulator::axis(int index) {
  std::lock_guard lk(mu_);
  advance_locked(unit_now_ns_locked());
  return axes_.at(static_cast<std::size_t>(index));
}

SimCounters PtuSimulator::counters() const {
  std::lock_guard lk(mu_);
  return counters_;
}

SimLineSettings PtuSimulator::line_settings() const {
  std::lock_guard lk(mu_);
  SimLineSettings s;
  termios tio{};
  if (slave_keep_fd_ < 0 || ::tcgetattr(slave_keep_fd_, &tio) != 0) return s;
  s.baud = from_speed(::cfgetispeed(&tio));
  switch (tio.c_cflag & CSIZE) {
    case CS5:
      s.data_bits = 5;
      break;
    case CS6:
      s.data_bits = 6;
      break;
    case CS7:
      s.data_bits = 7;
      break;
    default:
      s.data_bits = 8;
      break;
  }
  s.parity = (tio.c_cflag & PARENB) ? ((tio.c_cflag & PARODD) ? 'O' : 'E') : 'N';
  s.stop_bits = (tio.c_cflag & CSTOPB) ? 2 : 1;
  s.raw = (tio.c_lflag & (ICANON | ECHO)) == 0;
  return s;
}

double PtuSimulator::resolution_rad() const { return res_rad_; }

bool PtuSimulator::echo_enabled() const {
  std::lock_guard lk(mu_);
  return settings_.echo;
}

bool PtuSimulator::terse_feedback() const {
  std::lock_guard lk(mu_);
  return settings_.terse;
}

void PtuSimulator::set_reply_delay_ms(int delay_ms) {
  std::lock_guard lk(mu_);
  delay_ms_ = std::max(delay_ms, 0);
}

void PtuSimulator::drop_output_bytes(int n) {
  std::lock_guard lk(mu_);
  drop_bytes_ += std::max(n, 0);
}

void PtuSimulator::inject_output(const std::string& bytes) {
  {
    std::lock_guard lk(mu_);
    send_locked(bytes);
  }
  wake();
}

void PtuSimulator::set_silent(bool silent) {
  std::lock_guard lk(mu_);
  silent_ = silent;
  if (silent) token_.clear();
}

void PtuSimulator::unplug() {
  {
    std::lock_guard lk(mu_);
    close_pty_locked();
  }
  wake();
}

void PtuSimulator::replug(bool power_cycle) {
  {
    std::lock_guard lk(mu_);
    if (master_fd_ < 0) open_pty_locked();
    if (power_cycle) start_reset_locked(true);
  }
  wake();
}

void PtuSimulator::power_cycle() {
  {
    std::lock_guard lk(mu_);
    start_reset_locked(true);
  }
  wake();
}

bool PtuSimulator::wait_for_angles(const std::function<bool(const SimAngles&)>& pred,
                                   int timeout_ms) {
  std::unique_lock lk(mu_);
  return angles_cv_.wait_for(lk, std::chrono::milliseconds(timeout_ms), [&] {
    advance_locked(unit_now_ns_locked());
    return pred(angles_locked());
  });
}

}  // namespace hmc::sim
