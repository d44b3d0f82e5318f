// The shared config data is found beside an installed tool first, then in the source tree.
#include "core/data_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "../common/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using hmc::test_support::TempDir;

TEST(DataDir, InstalledToolFindsShareBesideItsBinDir) {
  TempDir tmp("hmc_data_dir_");
  const fs::path prefix = tmp.path() / "usr";
  fs::create_directories(prefix / "bin");
  fs::create_directories(prefix / "share/hmc/config");
  const fs::path source = tmp.path() / "src/config";
  fs::create_directories(source);
  EXPECT_EQ(hmc::find_config_dir(prefix / "bin/hmc-synth", source), prefix / "share/hmc/config");
}

TEST(DataDir, BuildTreeToolFallsBackToTheSourceTree) {
  TempDir tmp("hmc_data_dir_");
  fs::create_directories(tmp.path() / "build/tools");
  const fs::path source = tmp.path() / "src/config";
  fs::create_directories(source);
  EXPECT_EQ(hmc::find_config_dir(tmp.path() / "build/tools/hmc-synth", source), source);
}

TEST(DataDir, NeitherPlaceIsAnErrorNamingBoth) {
  TempDir tmp("hmc_data_dir_");
  const fs::path exe = tmp.path() / "opt/bin/hmc-synth";
  const fs::path source = tmp.path() / "gone/config";
  try {
    hmc::find_config_dir(exe, source);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find((tmp.path() / "opt/share/hmc/config").string()), std::string::npos) << what;
    EXPECT_NE(what.find(source.string()), std::string::npos) << what;
    EXPECT_NE(what.find("reinstall"), std::string::npos) << what;
  }
}

TEST(DataDir, RunningExecutableIsThisTest) {
  EXPECT_EQ(hmc::running_executable().filename(), "core_test");
}

}  // namespace
