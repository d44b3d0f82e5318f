// Short synthetic recordings for end-to-end tests, made with the build's hmc-synth.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace hmc::test_support {

/// Runs `hmc-synth <args> --out <dir>` unless `dir` already holds a recording, and returns
/// `dir`; returns an empty path if hmc-synth failed (its output is in `<dir>.log`). The
/// recording is written under a private name and renamed, so test processes that ctest runs in
/// parallel never see a half-written one.
inline std::filesystem::path synthesize(const std::filesystem::path& dir, const std::string& args) {
  namespace fs = std::filesystem;
  if (fs::exists(dir / "frames.csv")) return dir;
  const fs::path tmp = dir.string() + ".tmp" + std::to_string(::getpid());
  fs::remove_all(tmp);
  fs::create_directories(dir.parent_path());
  const std::string cmd = std::string(HMC_BINARY_DIR) + "/tools/hmc-synth " + args + " --out " +
                          tmp.string() + " > " + dir.string() + ".log 2>&1";
  if (std::system(cmd.c_str()) != 0) return {};
  std::error_code ec;
  fs::rename(tmp, dir, ec);
  if (ec) fs::remove_all(tmp);  // another process won the race; its recording is complete
  return dir;
}

}  // namespace hmc::test_support
