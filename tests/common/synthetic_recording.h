// Short synthetic recordings for end-to-end tests, made with the build's hmc-synth.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace hmc::test_support {

/// Runs `hmc-synth <args> --out <dir>-<build>` unless that directory already holds a recording,
/// and returns it; returns an empty path if hmc-synth failed (its output is in `<dir>.log`).
/// <build> is the hmc-synth binary's modification time, so a recording kept in a temporary
/// directory by an earlier build is never mistaken for this build's. The recording is written
/// under a private name and renamed, so test processes that ctest runs in parallel never see a
/// half-written one.
inline std::filesystem::path synthesize(const std::filesystem::path& name,
                                        const std::string& args) {
  namespace fs = std::filesystem;
  const fs::path synth = fs::path(HMC_BINARY_DIR) / "tools" / "hmc-synth";
  std::error_code ec;
  const auto built = fs::last_write_time(synth, ec);
  const fs::path dir =
      name.string() + "-" +
      (ec ? std::string("unknown")
          : std::to_string(static_cast<uint64_t>(built.time_since_epoch().count())));
  if (fs::exists(dir / "frames.csv")) return dir;
  const fs::path tmp = dir.string() + ".tmp" + std::to_string(::getpid());
  fs::remove_all(tmp);
  fs::create_directories(dir.parent_path());
  const std::string cmd =
      synth.string() + " " + args + " --out " + tmp.string() + " > " + name.string() + ".log 2>&1";
  if (std::system(cmd.c_str()) != 0) return {};
  fs::rename(tmp, dir, ec);
  if (ec) fs::remove_all(tmp);  // another process won the race; its recording is complete
  return dir;
}

}  // namespace hmc::test_support
