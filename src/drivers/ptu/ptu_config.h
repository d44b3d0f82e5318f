// Configuration of the FLIR / Directed Perception PTU driver (the `ptu` section of a live rig).
#pragma once

#include <array>
#include <string>

#include "core/config.h"

namespace hmc::drivers {

enum class Parity { kNone, kEven, kOdd };
inline constexpr std::array<config::EnumName<Parity>, 3> kParityNames{{
    {"none", Parity::kNone},
    {"even", Parity::kEven},
    {"odd", Parity::kOdd},
}};

struct PtuConfig {
  /// Serial device, e.g. /dev/ttyUSB0 or a stable /dev/serial/by-id/... link (path).
  std::string port = "/dev/ttyUSB0";
  /// Line speed, bit/s; the PTU-D46 ships at 9600.
  int baud = 9600;
  /// Data bits per character (count).
  int data_bits = 8;
  /// Parity bit (none, even, odd).
  Parity parity = Parity::kNone;
  /// Stop bits (count).
  int stop_bits = 1;
  /// Time allowed for one reply, ms.
  int reply_timeout_ms = 250;
  /// Times a protocol command is sent again after a timeout (count).
  int retries = 2;
  /// Quiet time that ends a banner or a burst of garbage before talking, ms.
  int quiet_ms = 30;
  /// Longest wait for a start-up banner to end, ms.
  int startup_timeout_ms = 2000;
  /// Time a reset (`R`) may take before the unit answers again, ms.
  int reset_timeout_ms = 30000;
  /// Period of position measurements while idle, ms.
  int poll_period_ms = 50;
  /// Wait between attempts to reopen a lost port, ms.
  int reopen_period_ms = 200;
  /// Consecutive failed exchanges after which the port is closed and reopened (count).
  int max_consecutive_failures = 3;
  /// Commands waiting for the worker; the oldest is dropped when full (count).
  int queue_capacity = 4;
  /// Measured positions kept for pan_tilt_at() (count).
  int history_size = 256;

  template <typename Archive>
  void serialize(Archive& a) {
    a("port", port);
    a("baud", baud, config::Range{300, 230400});
    a("data_bits", data_bits, config::Range{5, 8});
    a("parity", parity, kParityNames);
    a("stop_bits", stop_bits, config::Range{1, 2});
    a("reply_timeout_ms", reply_timeout_ms, config::Range{10, 10000});
    a("retries", retries, config::Range{0, 10});
    a("quiet_ms", quiet_ms, config::Range{1, 1000});
    a("startup_timeout_ms", startup_timeout_ms, config::Range{10, 60000});
    a("reset_timeout_ms", reset_timeout_ms, config::Range{100, 120000});
    a("poll_period_ms", poll_period_ms, config::Range{1, 10000});
    a("reopen_period_ms", reopen_period_ms, config::Range{10, 60000});
    a("max_consecutive_failures", max_consecutive_failures, config::Range{1, 100});
    a("queue_capacity", queue_capacity, config::Range{1, 64});
    a("history_size", history_size, config::Range{2, 100000});
  }
  /// Throws config::ConfigError for an empty port or a baud rate termios does not offer.
  void validate() const;
};

}  // namespace hmc::drivers
