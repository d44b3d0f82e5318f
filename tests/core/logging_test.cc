#include "core/logging.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace hmc {
namespace {

TEST(Logging, WritesRotatingFileAndRespectsLevel) {
  const auto dir = std::filesystem::temp_directory_path() / "hmc_logging_test";
  std::filesystem::remove_all(dir);
  LogConfig config;
  config.file = (dir / "hmc.log").string();
  config.console = false;
  config.level = LogLevel::kWarn;
  {
    LoggingSession session(config);
    spdlog::info("hidden message");
    spdlog::warn("visible message {}", 42);
  }
  std::ifstream in(config.file);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("visible message 42"), std::string::npos);
  EXPECT_EQ(text.str().find("hidden message"), std::string::npos);
}

TEST(Logging, UnwritableFileIsAClearError) {
  LogConfig config;
  config.file = "/proc/hmc-cannot-write-here/x.log";
  config.console = false;
  EXPECT_THROW(LoggingSession session(config), config::ConfigError);
}

}  // namespace
}  // namespace hmc
