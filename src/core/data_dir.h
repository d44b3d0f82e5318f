// Where a tool finds the shared data it ships with: the repository's config/ folders (body,
// skeletons, skin, rigs, scenes, subjects, benchmark, default.yaml). An installed tool finds them
// relative to itself (/usr/bin/hmc-synth -> /usr/share/hmc/config), a tool in the build tree in
// the source tree it was built from.
#pragma once

#include <filesystem>
#include <vector>

namespace hmc {

/// The running executable, from /proc/self/exe; empty if that cannot be read.
std::filesystem::path running_executable();

/// The places a tool at `exe` looks for the shared config data, in order:
/// `<exe dir>/../share/hmc/config` (an installed tool; omitted when `exe` is empty), then
/// `source_config_dir` (the source tree's config/, compiled into a build-tree tool).
std::vector<std::filesystem::path> config_dir_candidates(
    const std::filesystem::path& exe, const std::filesystem::path& source_config_dir);

/// The first of config_dir_candidates() that is a directory. Throws std::runtime_error naming
/// every place looked at when none is (reinstall the package, or rebuild in the source tree).
std::filesystem::path find_config_dir(const std::filesystem::path& exe,
                                      const std::filesystem::path& source_config_dir);

}  // namespace hmc
