// A raw termios serial port with timeouts (poll(2)); the only place errno is looked at.
// Thread-compatible: one thread uses a port at a time.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include "drivers/ptu/ptu_config.h"

namespace hmc::drivers {

/// The port could not be opened or configured, or the device went away (unplugged).
class SerialError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SerialSettings {
  int baud = 9600;    ///< bit/s
  int data_bits = 8;  ///< 5..8
  Parity parity = Parity::kNone;
  int stop_bits = 1;  ///< 1 or 2
};

/// True when termios offers `baud` as a standard rate.
bool is_supported_baud(int baud);

class SerialPort {
 public:
  /// Opens `path` in raw mode with the settings; throws SerialError naming the path, the
  /// reason and what to check.
  SerialPort(const std::string& path, const SerialSettings& settings);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// Writes all of `data` within `timeout_ms`; throws SerialError if the device is gone or
  /// the write cannot finish in time.
  void write_all(std::string_view data, int timeout_ms);

  /// Waits up to `timeout_ms` for input and reads what is there (at most `size` bytes).
  /// Returns 0 on timeout; throws SerialError when the device has gone away.
  std::size_t read_some(char* buffer, std::size_t size, int timeout_ms);

  /// Discards input the kernel has buffered but nobody read yet.
  void flush_input();

  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace hmc::drivers
