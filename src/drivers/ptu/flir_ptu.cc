#include "drivers/ptu/flir_ptu.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include "core/clock.h"
#include "drivers/ptu/ptu_protocol.h"
#include "drivers/ptu/serial_port.h"

namespace hmc::drivers {
namespace {

namespace proto = ptu_protocol;

constexpr int64_t kMs = 1'000'000;

/// No reply within the timeout, after all retries.
class ExchangeTimeout : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
/// The driver is shutting down; unwinds a long wait.
class Stopping : public std::runtime_error {
 public:
  Stopping() : std::runtime_error("stopping") {}
};

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool looks_like_banner(std::string_view text) {
  const std::string l = lower(text);
  return l.find("pan-tilt") != std::string::npos || l.find("initializ") != std::string::npos;
}

int slot(PanTiltCommand::Kind k) {
  switch (k) {
    case PanTiltCommand::Kind::kMoveTo:
    case PanTiltCommand::Kind::kMoveBy:
    case PanTiltCommand::Kind::kHalt:
      return 0;
    case PanTiltCommand::Kind::kSpeed:
      return 1;
    case PanTiltCommand::Kind::kAcceleration:
      return 2;
    case PanTiltCommand::Kind::kReset:
      return 3;
  }
  return 0;
}

}  // namespace

FlirPtu::FlirPtu(const PtuConfig& config) : config_(config), history_(config.history_size) {
  try {
    config_.validate();
  } catch (const config::ConfigError& e) {
    throw config::ConfigError(std::string("ptu: ") + e.what());
  }
  rx_.reserve(512);
  queue_.reserve(static_cast<std::size_t>(config_.queue_capacity) + 1);
  try {
    connect();
  } catch (const ExchangeTimeout& e) {
    throw std::runtime_error("PTU on " + config_.port + " does not answer (" + e.what() +
                             "); check that the unit is powered, the cable, and that ptu.baud (" +
                             std::to_string(config_.baud) +
                             ") matches the unit (it ships at 9600)");
  } catch (const SerialError& e) {
    throw std::runtime_error(std::string("PTU: ") + e.what());
  }
  spdlog::info("PTU {}: ready; config:\n{}", config_.port, config::dump(config_));
  worker_ = std::thread([this] { run(); });
}

FlirPtu::~FlirPtu() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
  }
  work_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void FlirPtu::bump(uint64_t PanTiltStats::*counter, uint64_t n) {
  std::lock_guard lk(mu_);
  stats_.*counter += n;
}

// ---------------------------------------------------------------------------------------------
// Caller side.

void FlirPtu::push_locked(const Queued& q) {
  const int s = slot(q.kind);
  const bool reset = q.kind == PanTiltCommand::Kind::kReset;
  const auto before = queue_.size();
  std::erase_if(queue_, [&](const Queued& o) { return reset || slot(o.kind) == s; });
  stats_.commands_superseded += before - queue_.size();
  while (queue_.size() >= static_cast<std::size_t>(config_.queue_capacity)) {
    queue_.erase(queue_.begin());
    ++stats_.commands_superseded;
  }
  queue_.push_back(q);
  ++stats_.commands_queued;
}

CommandResult FlirPtu::command(const PanTiltCommand& cmd) {
  using Kind = PanTiltCommand::Kind;
  std::unique_lock lk(mu_);
  if (!limits_known_) {
    ++stats_.commands_refused;
    return CommandResult::kNotReady;
  }
  if (!std::isfinite(cmd.pan) || !std::isfinite(cmd.tilt)) {
    ++stats_.commands_refused;
    return CommandResult::kRefused;
  }
  const Device& d = device_;
  Queued q{cmd.kind, 0, 0};
  bool ok = true;
  switch (cmd.kind) {
    case Kind::kMoveTo:
    case Kind::kMoveBy: {
      q.pan = std::lround(cmd.pan / d.pan_res_rad);
      q.tilt = std::lround(cmd.tilt / d.tilt_res_rad);
      if (cmd.kind == Kind::kMoveBy) {
        q.pan += target_pan_;
        q.tilt += target_tilt_;
        q.kind = Kind::kMoveTo;
      }
      ok = q.pan >= d.pan_min && q.pan <= d.pan_max && q.tilt >= d.tilt_min && q.tilt <= d.tilt_max;
      break;
    }
    case Kind::kSpeed:
      q.pan = std::lround(cmd.pan / d.pan_res_rad);
      q.tilt = std::lround(cmd.tilt / d.tilt_res_rad);
      ok = q.pan >= d.pan_speed_min && q.pan <= d.pan_speed_max && q.tilt >= d.tilt_speed_min &&
           q.tilt <= d.tilt_speed_max;
      break;
    case Kind::kAcceleration:
      q.pan = std::lround(cmd.pan / d.pan_res_rad);
      q.tilt = std::lround(cmd.tilt / d.tilt_res_rad);
      ok = q.pan > 0 && q.tilt > 0;
      break;
    case Kind::kHalt:
    case Kind::kReset:
      break;
  }
  if (!ok) {
    ++stats_.commands_refused;
    return CommandResult::kRefused;
  }
  if (q.kind == Kind::kMoveTo) {
    target_pan_ = q.pan;
    target_tilt_ = q.tilt;
  }
  push_locked(q);
  lk.unlock();
  work_cv_.notify_all();
  return CommandResult::kQueued;
}

PanTiltState FlirPtu::state() const {
  std::lock_guard lk(mu_);
  return state_;
}

PanTiltLimits FlirPtu::limits() const {
  std::lock_guard lk(mu_);
  return limits_;
}

PanTiltStats FlirPtu::stats() const {
  std::lock_guard lk(mu_);
  return stats_;
}

std::optional<PanTiltSample> FlirPtu::pan_tilt_at(int64_t t_ns) const {
  std::lock_guard lk(mu_);
  return history_.at(t_ns);
}

bool FlirPtu::wait_for(const std::function<bool(const PanTiltState&, const PanTiltStats&)>& pred,
                       std::chrono::milliseconds timeout) const {
  std::unique_lock lk(mu_);
  return state_cv_.wait_for(lk, timeout, [&] { return pred(state_, stats_); });
}

bool FlirPtu::wait_idle(std::chrono::milliseconds timeout) const {
  std::unique_lock lk(mu_);
  return state_cv_.wait_for(lk, timeout, [&] { return queue_.empty() && !busy_; });
}

// ---------------------------------------------------------------------------------------------
// Worker side.

void FlirPtu::run() {
  std::unique_lock lk(mu_);
  while (!stop_) {
    if (!port_) {
      lk.unlock();
      bool ok = false;
      try {
        connect();
        ok = true;
      } catch (const Stopping&) {
        break;
      } catch (const std::exception& e) {
        port_.reset();
        spdlog::debug("PTU {}: reopen failed: {}", config_.port, e.what());
      }
      lk.lock();
      if (ok) {
        ++stats_.reopens;
        spdlog::info("PTU {}: reconnected", config_.port);
        state_cv_.notify_all();
        continue;
      }
      work_cv_.wait_for(lk, std::chrono::milliseconds(config_.reopen_period_ms),
                        [&] { return stop_.load(); });
      continue;
    }
    const auto until =
        std::chrono::steady_clock::time_point(std::chrono::nanoseconds(next_poll_ns_));
    work_cv_.wait_until(lk, until, [&] { return stop_ || !queue_.empty(); });
    if (stop_) break;
    std::optional<Queued> job;
    if (!queue_.empty()) {
      job = queue_.front();
      queue_.erase(queue_.begin());
    }
    busy_ = true;
    lk.unlock();
    try {
      if (needs_init_) {
        bump(&PanTiltStats::resets_seen);
        initialise();
      }
      if (job) {
        try {
          execute(*job);
        } catch (const ExchangeTimeout&) {
          bump(&PanTiltStats::commands_failed);
          throw;
        }
      }
      if (monotonic_now_ns() >= next_poll_ns_) measure();
      consecutive_failures_ = 0;
    } catch (const Stopping&) {
      lk.lock();
      break;
    } catch (const ExchangeTimeout& e) {
      ++consecutive_failures_;
      spdlog::warn("PTU {}: {}", config_.port, e.what());
      next_poll_ns_ = monotonic_now_ns() + config_.poll_period_ms * kMs;
      if (consecutive_failures_ >= config_.max_consecutive_failures) {
        disconnect("no answer after " + std::to_string(consecutive_failures_) + " attempts");
      }
    } catch (const SerialError& e) {
      disconnect(e.what());
    } catch (const std::exception& e) {
      // An error reply during re-initialisation, or a reply that makes no sense: start over.
      disconnect(e.what());
    }
    lk.lock();
    busy_ = false;
    state_cv_.notify_all();
  }
  busy_ = false;
  state_cv_.notify_all();
}

void FlirPtu::disconnect(const std::string& why) {
  spdlog::warn("PTU {}: connection lost ({}); reopening every {} ms", config_.port, why,
               config_.reopen_period_ms);
  port_.reset();
  rx_.clear();
  consecutive_failures_ = 0;
  std::lock_guard lk(mu_);
  ++stats_.disconnects;
  state_.connected = false;
  state_cv_.notify_all();
}

void FlirPtu::connect() {
  port_ = std::make_unique<SerialPort>(
      config_.port,
      SerialSettings{config_.baud, config_.data_bits, config_.parity, config_.stop_bits});
  rx_.clear();
  drain_until_quiet(config_.quiet_ms, config_.startup_timeout_ms);
  initialise();
}

void FlirPtu::initialise() {
  needs_init_ = false;
  exchange_ok("ED", Expect::kAck);
  exchange_ok("FT", Expect::kAck);
  exchange_ok("CI", Expect::kAck);
  exchange_ok("I", Expect::kAck);
  Device d;
  d.pan_res_rad = query_double("PR") * proto::kArcsecToRad;
  d.tilt_res_rad = query_double("TR") * proto::kArcsecToRad;
  if (!(d.pan_res_rad > 0.0) || !(d.tilt_res_rad > 0.0)) {
    throw std::runtime_error("PTU on " + config_.port +
                             " reported a resolution that is not "
                             "positive; check that the device is a PTU-D46/E46");
  }
  d.pan_min = query_long("PN");
  d.pan_max = query_long("PX");
  d.tilt_min = query_long("TN");
  d.tilt_max = query_long("TX");
  d.pan_speed_min = query_long("PL");
  d.pan_speed_max = query_long("PU");
  d.tilt_speed_min = query_long("TL");
  d.tilt_speed_max = query_long("TU");
  const long ps = query_long("PS");
  const long ts = query_long("TS");
  const long pp = query_long("PP");
  const long tp = query_long("TP");
  needs_init_ = false;  // echo seen before ED took effect is expected here
  std::lock_guard lk(mu_);
  device_ = d;
  limits_ = PanTiltLimits{d.pan_min * d.pan_res_rad,
                          d.pan_max * d.pan_res_rad,
                          d.tilt_min * d.tilt_res_rad,
                          d.tilt_max * d.tilt_res_rad,
                          d.pan_speed_min * d.pan_res_rad,
                          d.pan_speed_max * d.pan_res_rad,
                          d.tilt_speed_min * d.tilt_res_rad,
                          d.tilt_speed_max * d.tilt_res_rad,
                          d.pan_res_rad,
                          d.tilt_res_rad};
  limits_known_ = true;
  state_.connected = true;
  state_.pan_speed_rad_s = ps * d.pan_res_rad;
  state_.tilt_speed_rad_s = ts * d.tilt_res_rad;
  // The unit's own position is the reference for relative moves until a new target is sent,
  // unless a move is already waiting (queued while the unit was away): that one stands.
  const bool move_queued = std::any_of(queue_.begin(), queue_.end(), [](const Queued& q) {
    return slot(q.kind) == slot(PanTiltCommand::Kind::kMoveTo);
  });
  if (!move_queued) {
    target_pan_ = pp;
    target_tilt_ = tp;
  }
  state_.pan_target_rad = pp * d.pan_res_rad;
  state_.tilt_target_rad = tp * d.tilt_res_rad;
  next_poll_ns_ = 0;
  state_cv_.notify_all();
}

void FlirPtu::execute(const Queued& q) {
  using Kind = PanTiltCommand::Kind;
  auto send_pair = [&](const char* pan_cmd, const char* tilt_cmd) {
    const Answer a = exchange(std::string(pan_cmd) + std::to_string(q.pan), Expect::kAck);
    const Answer b = exchange(std::string(tilt_cmd) + std::to_string(q.tilt), Expect::kAck);
    if (!a.ok || !b.ok) {
      bump(&PanTiltStats::commands_failed);
      spdlog::warn("PTU {}: {} {} / {} {} refused: {}", config_.port, pan_cmd, q.pan, tilt_cmd,
                   q.tilt, !a.ok ? a.text : b.text);
    }
    return a.ok && b.ok;
  };
  switch (q.kind) {
    case Kind::kMoveTo:
    case Kind::kMoveBy:
      if (send_pair("PP", "TP")) {
        std::lock_guard lk(mu_);
        state_.pan_target_rad = q.pan * device_.pan_res_rad;
        state_.tilt_target_rad = q.tilt * device_.tilt_res_rad;
      }
      break;
    case Kind::kSpeed:
      if (send_pair("PS", "TS")) {
        std::lock_guard lk(mu_);
        state_.pan_speed_rad_s = q.pan * device_.pan_res_rad;
        state_.tilt_speed_rad_s = q.tilt * device_.tilt_res_rad;
      }
      break;
    case Kind::kAcceleration:
      send_pair("PA", "TA");
      break;
    case Kind::kHalt: {
      const Answer a = exchange("H", Expect::kAck);
      if (!a.ok) bump(&PanTiltStats::commands_failed);
      measure();
      std::lock_guard lk(mu_);
      // Relative moves start from where the halt caught the unit (it may still be braking).
      target_pan_ = std::lround(state_.pan_rad / device_.pan_res_rad);
      target_tilt_ = std::lround(state_.tilt_rad / device_.tilt_res_rad);
      state_.pan_target_rad = state_.pan_rad;
      state_.tilt_target_rad = state_.tilt_rad;
      break;
    }
    case Kind::kReset:
      reset_unit();
      break;
  }
}

void FlirPtu::reset_unit() {
  drain_until_quiet(config_.quiet_ms, config_.reply_timeout_ms);
  port_->write_all("R ", config_.reply_timeout_ms);
  bump(&PanTiltStats::commands_sent);
  // The unit prints its banner, moves both axes to their stops and back (!T!T!P!P) and ends
  // with '*'. Anything else in between is noise.
  const int64_t deadline = monotonic_now_ns() + config_.reset_timeout_ms * kMs;
  std::string line;
  while (true) {
    if (!read_line(line, deadline)) {
      throw ExchangeTimeout("no '*' within " + std::to_string(config_.reset_timeout_ms) +
                            " ms after reset (R)");
    }
    const proto::Reply r = proto::parse_line(line);
    if (r.pan_limit_hits + r.tilt_limit_hits > 0) {
      bump(&PanTiltStats::limit_hits, static_cast<uint64_t>(r.pan_limit_hits + r.tilt_limit_hits));
    }
    if (r.kind == proto::Reply::Kind::kAck) break;
  }
  bump(&PanTiltStats::resets_seen);
  initialise();
}

void FlirPtu::measure() {
  const Answer p = exchange_ok("PP", Expect::kValue);
  const Answer t = exchange_ok("TP", Expect::kValue);
  const auto pv = proto::first_number(p.text);
  const auto tv = proto::first_number(t.text);
  if (!pv || !tv)
    throw ExchangeTimeout("unreadable position reply '" + p.text + "' / '" + t.text + "'");
  std::lock_guard lk(mu_);
  const double pan = *pv * device_.pan_res_rad;
  const double tilt = *tv * device_.tilt_res_rad;
  history_.push_pan(p.t_sample_ns, pan);
  history_.push_tilt(t.t_sample_ns, tilt);
  state_.valid = true;
  state_.t_ns = (p.t_sample_ns + t.t_sample_ns) / 2;
  state_.pan_rad = pan;
  state_.tilt_rad = tilt;
  ++state_.measurements;
  ++stats_.polls;
  next_poll_ns_ = monotonic_now_ns() + config_.poll_period_ms * kMs;
  state_cv_.notify_all();
}

long FlirPtu::query_long(std::string_view cmd) { return std::lround(query_double(cmd)); }

double FlirPtu::query_double(std::string_view cmd) {
  const Answer a = exchange_ok(cmd, Expect::kValue);
  const auto v = proto::first_number(a.text);
  if (!v) {
    throw std::runtime_error("PTU on " + config_.port + ": no number in the reply to " +
                             std::string(cmd) + ": '" + a.text + "'");
  }
  return *v;
}

FlirPtu::Answer FlirPtu::exchange_ok(std::string_view cmd, Expect expect) {
  Answer a = exchange(cmd, expect);
  if (!a.ok) {
    throw std::runtime_error("PTU on " + config_.port + " refused '" + std::string(cmd) +
                             "': " + a.text);
  }
  return a;
}

FlirPtu::Answer FlirPtu::exchange(std::string_view cmd, Expect expect) {
  const std::string wire = std::string(cmd) + " ";
  // Time for the command to reach the unit at the line rate (10 bits per character).
  const int64_t transit_ns =
      static_cast<int64_t>(wire.size()) * 10 * 1'000'000'000LL / config_.baud;
  std::string line;
  for (int attempt = 0; attempt <= config_.retries; ++attempt) {
    if (stop_) throw Stopping();
    if (attempt > 0) {
      bump(&PanTiltStats::retries);
      // A late reply to the previous attempt must not be taken for this one's.
      drain_until_quiet(config_.quiet_ms, config_.reply_timeout_ms);
    } else {
      drain_until_quiet(0, 0);
    }
    port_->write_all(wire, config_.reply_timeout_ms);
    const int64_t t_sent = monotonic_now_ns();
    bump(&PanTiltStats::commands_sent);
    const int64_t deadline = t_sent + config_.reply_timeout_ms * kMs;
    while (read_line(line, deadline)) {
      const int64_t t_recv = monotonic_now_ns();
      const proto::Reply r = proto::parse_line(line);
      if (r.pan_limit_hits + r.tilt_limit_hits > 0) {
        bump(&PanTiltStats::limit_hits,
             static_cast<uint64_t>(r.pan_limit_hits + r.tilt_limit_hits));
      }
      // Text before a reply, or a line that is no reply: our own command echoed back means
      // the unit came back in echo mode (it reset); a banner means the same; the rest is noise.
      const std::string& unsolicited = r.kind == proto::Reply::Kind::kNoise ? r.text : r.prefix;
      if (!unsolicited.empty()) {
        const std::string p = lower(unsolicited);
        if (p.rfind(lower(cmd), 0) == 0) {
          needs_init_ = true;
        } else {
          bump(&PanTiltStats::garbage_bytes, r.garbage_bytes);
          if (looks_like_banner(unsolicited)) needs_init_ = true;
        }
      }
      switch (r.kind) {
        case proto::Reply::Kind::kNoise:
          continue;
        case proto::Reply::Kind::kError:
          bump(&PanTiltStats::error_replies);
          return Answer{false, r.text, t_recv};
        case proto::Reply::Kind::kAck:
          if (expect == Expect::kValue) {
            bump(&PanTiltStats::garbage_bytes, 1);  // a stale acknowledgement
            continue;
          }
          return Answer{true, {}, std::min(t_sent + transit_ns, t_recv)};
        case proto::Reply::Kind::kValue:
          if (expect == Expect::kAck) {
            bump(&PanTiltStats::garbage_bytes, line.size());  // a stale value
            continue;
          }
          return Answer{true, r.text, std::min(t_sent + transit_ns, t_recv)};
      }
    }
    bump(&PanTiltStats::timeouts);
  }
  throw ExchangeTimeout("no reply to '" + std::string(cmd) + "' within " +
                        std::to_string(config_.reply_timeout_ms) + " ms, " +
                        std::to_string(config_.retries + 1) + " attempts");
}

bool FlirPtu::read_line(std::string& line, int64_t deadline_ns) {
  char buf[256];
  while (true) {
    const auto nl = rx_.find('\n');
    if (nl != std::string::npos) {
      line.assign(rx_, 0, nl);
      rx_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      return true;
    }
    if (stop_) throw Stopping();
    const int64_t left_ns = deadline_ns - monotonic_now_ns();
    if (left_ns <= 0) return false;
    // Wake at least every 100 ms so a shutdown is not held up by a long reset wait.
    const int wait_ms = static_cast<int>(std::min<int64_t>((left_ns + kMs - 1) / kMs, 100));
    const std::size_t n = port_->read_some(buf, sizeof buf, wait_ms);
    rx_.append(buf, n);
    if (rx_.size() > 4096) {
      // A line this long is noise; keep the tail in case a reply starts in it.
      bump(&PanTiltStats::garbage_bytes, rx_.size() - 256);
      rx_.erase(0, rx_.size() - 256);
    }
  }
}

void FlirPtu::drain_until_quiet(int quiet_ms, int max_ms) {
  char buf[256];
  const int64_t end = monotonic_now_ns() + static_cast<int64_t>(max_ms) * kMs;
  while (true) {
    const int64_t left = (end - monotonic_now_ns()) / kMs;
    const int wait = static_cast<int>(std::clamp<int64_t>(left, 0, quiet_ms));
    const std::size_t n = port_->read_some(buf, sizeof buf, wait);
    if (n == 0) break;
    rx_.append(buf, n);
    if (max_ms > 0 && monotonic_now_ns() >= end) break;
  }
  if (rx_.empty()) return;
  // Whatever is here was not asked for: banners, late replies, limit notifications, noise.
  std::string_view rest = rx_;
  while (!rest.empty()) {
    const auto nl = rest.find('\n');
    const std::string_view piece = rest.substr(0, nl);
    const proto::Reply r = proto::parse_line(piece);
    if (r.pan_limit_hits + r.tilt_limit_hits > 0) {
      bump(&PanTiltStats::limit_hits, static_cast<uint64_t>(r.pan_limit_hits + r.tilt_limit_hits));
    }
    if (looks_like_banner(piece)) {
      needs_init_ = true;
    } else if (r.kind == proto::Reply::Kind::kNoise) {
      bump(&PanTiltStats::garbage_bytes, r.garbage_bytes);
    }
    if (nl == std::string_view::npos) break;
    rest.remove_prefix(nl + 1);
  }
  rx_.clear();
}

void PtuConfig::validate() const {
  if (port.empty()) {
    throw config::ConfigError("port: must name the serial device, e.g. /dev/ttyUSB0");
  }
  if (!is_supported_baud(baud)) {
    throw config::ConfigError("baud: " + std::to_string(baud) +
                              " is not a standard rate; use 9600 (the PTU default), 19200, "
                              "38400, 57600 or 115200");
  }
}

}  // namespace hmc::drivers
