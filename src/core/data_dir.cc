#include "core/data_dir.h"

#include <stdexcept>
#include <string>
#include <system_error>

namespace hmc {

std::filesystem::path running_executable() {
  std::error_code ec;
  std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe;
}

std::vector<std::filesystem::path> config_dir_candidates(
    const std::filesystem::path& exe, const std::filesystem::path& source_config_dir) {
  std::vector<std::filesystem::path> dirs;
  if (!exe.empty()) {
    dirs.push_back((exe.parent_path() / ".." / "share" / "hmc" / "config").lexically_normal());
  }
  if (!source_config_dir.empty()) dirs.push_back(source_config_dir);
  return dirs;
}

std::filesystem::path find_config_dir(const std::filesystem::path& exe,
                                      const std::filesystem::path& source_config_dir) {
  const std::vector<std::filesystem::path> dirs = config_dir_candidates(exe, source_config_dir);
  std::string tried;
  for (const std::filesystem::path& dir : dirs) {
    std::error_code ec;
    if (std::filesystem::is_directory(dir, ec)) return dir;
    tried += (tried.empty() ? "" : " nor ") + dir.string();
  }
  throw std::runtime_error(
      "the shared config data (skeletons/, subjects/, scenes/, skin/, ...) is in neither " +
      (tried.empty() ? std::string("(no place to look)") : tried) + " (" +
      (exe.empty() ? std::string("this tool") : exe.string()) +
      "): reinstall the hmc package, or run the tool from the build tree it was built in");
}

}  // namespace hmc
