// Helpers shared by the fuzz targets.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

namespace hmc::fuzz {

/// Writes `data` to this process's temp file `/tmp/hmc-fuzz-<pid>-<name>` (reused from one input
/// to the next) and returns its path, for parsers that read a path.
inline std::filesystem::path write_temp(const std::string& name, const uint8_t* data,
                                        std::size_t size) {
  static const std::string prefix = "/tmp/hmc-fuzz-" + std::to_string(::getpid()) + "-";
  std::filesystem::path path = prefix + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  return path;
}

}  // namespace hmc::fuzz
