#include "core/files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "../common/temp_dir.h"

namespace hmc {
namespace {

std::string read_error(const std::filesystem::path& file) {
  try {
    read_file(file, "frames.csv");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Files, ReadFileReturnsTheBytes) {
  test_support::TempDir tmp("hmc_files_");
  const std::filesystem::path file = tmp.path() / "a.txt";
  std::ofstream(file, std::ios::binary) << std::string("x\0y\n", 4);
  EXPECT_EQ(read_file(file, "test file"), std::string("x\0y\n", 4));
}

// Each way a named input cannot be read says which file and why.
TEST(Files, ReadFileNamesTheFileAndWhy) {
  test_support::TempDir tmp("hmc_files_");
  EXPECT_EQ(read_error(tmp.path()),
            tmp.path().string() + ": frames.csv is a directory; name the file itself");
  const std::string missing = read_error(tmp.path() / "none.csv");
  EXPECT_NE(missing.find("none.csv: frames.csv cannot be opened: No such file or directory"),
            std::string::npos)
      << missing;
  const std::string device = read_error("/dev/zero");
  EXPECT_NE(device.find("/dev/zero: frames.csv is not a regular file"), std::string::npos)
      << device;
}

TEST(Files, CheckWritableCreatesTheFileOrNamesIt) {
  test_support::TempDir tmp("hmc_files_");
  check_writable(tmp.path() / "trace.json", "--trace file");
  EXPECT_TRUE(std::filesystem::exists(tmp.path() / "trace.json"));
  try {
    check_writable("/proc/hmc-no-such-dir/trace.json", "--trace file");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "/proc/hmc-no-such-dir/trace.json: cannot write the --trace file: "),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hmc
