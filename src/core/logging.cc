#include "core/logging.h"

#include <spdlog/async.h>
#include <spdlog/sinks/rotating_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <filesystem>
#include <vector>

namespace hmc {

spdlog::level::level_enum to_spdlog(LogLevel level) {
  switch (level) {
    case LogLevel::kTrace:
      return spdlog::level::trace;
    case LogLevel::kDebug:
      return spdlog::level::debug;
    case LogLevel::kInfo:
      return spdlog::level::info;
    case LogLevel::kWarn:
      return spdlog::level::warn;
    case LogLevel::kError:
      return spdlog::level::err;
    case LogLevel::kOff:
      return spdlog::level::off;
  }
  return spdlog::level::info;
}

LoggingSession::LoggingSession(const LogConfig& config, const std::string& name) {
  std::vector<spdlog::sink_ptr> sinks;
  if (config.console) sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!config.file.empty()) {
    const std::filesystem::path file(config.file);
    std::error_code ec;
    if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
    try {
      sinks.push_back(std::make_shared<spdlog::sinks::rotating_file_sink_mt>(
          config.file, static_cast<std::size_t>(config.max_file_mib) * 1024 * 1024,
          static_cast<std::size_t>(config.max_files)));
    } catch (const spdlog::spdlog_ex& e) {
      throw config::ConfigError("log.file '" + config.file + "': cannot open log file (" +
                                e.what() + "); check the directory exists and is writable");
    }
  }
  pool_ = std::make_shared<spdlog::details::thread_pool>(
      static_cast<std::size_t>(config.queue_size), 1);
  logger_ = std::make_shared<spdlog::async_logger>(name, sinks.begin(), sinks.end(), pool_,
                                                   spdlog::async_overflow_policy::overrun_oldest);
  logger_->set_level(to_spdlog(config.level));
  logger_->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%-5l%$ [%t] %v");
  logger_->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger_);
}

LoggingSession::~LoggingSession() {
  logger_->flush();
  auto plain = std::make_shared<spdlog::logger>(
      "hmc-exit", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  spdlog::set_default_logger(plain);
  logger_.reset();
  pool_.reset();
}

}  // namespace hmc
