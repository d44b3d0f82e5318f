// Logging set-up: an asynchronous spdlog logger writing to the console and to a rotating file,
// installed as spdlog's default logger for the lifetime of a LoggingSession. Library code logs
// through spdlog's free functions and never configures logging itself.
#pragma once

#include <spdlog/spdlog.h>

#include <array>
#include <memory>
#include <string>

#include "core/config.h"

namespace hmc {

enum class LogLevel { kTrace, kDebug, kInfo, kWarn, kError, kOff };
inline constexpr std::array<config::EnumName<LogLevel>, 6> kLogLevelNames{{
    {"trace", LogLevel::kTrace},
    {"debug", LogLevel::kDebug},
    {"info", LogLevel::kInfo},
    {"warn", LogLevel::kWarn},
    {"error", LogLevel::kError},
    {"off", LogLevel::kOff},
}};

struct LogConfig {
  /// Minimum level written: trace, debug, info, warn, error, off.
  LogLevel level = LogLevel::kInfo;
  /// Rotating log file path; empty means console only.
  std::string file;
  /// Size of one log file before it rotates, MiB.
  int max_file_mib = 10;
  /// Number of rotated files kept.
  int max_files = 5;
  /// Asynchronous queue length, messages; when full the oldest message is dropped so real-time
  /// threads never block on logging.
  int queue_size = 8192;
  /// Also write to the console (stderr).
  bool console = true;

  template <typename Archive>
  void serialize(Archive& a) {
    a("level", level, kLogLevelNames);
    a("file", file);
    a("max_file_mib", max_file_mib, config::Range{1, 4096});
    a("max_files", max_files, config::Range{1, 1000});
    a("queue_size", queue_size, config::Range{64, 1 << 20});
    a("console", console);
  }
};

/// Owns the async logger and its thread pool; restores a plain console logger on destruction
/// after flushing. Create one per process, in main(). Not thread-safe to construct.
class LoggingSession {
 public:
  explicit LoggingSession(const LogConfig& config, const std::string& name = "hmc");
  ~LoggingSession();
  LoggingSession(const LoggingSession&) = delete;
  LoggingSession& operator=(const LoggingSession&) = delete;

  spdlog::logger& logger() { return *logger_; }

 private:
  std::shared_ptr<spdlog::details::thread_pool> pool_;
  std::shared_ptr<spdlog::logger> logger_;
};

spdlog::level::level_enum to_spdlog(LogLevel level);

}  // namespace hmc
