// Test binaries that need a private network namespace re-execute themselves through
// tools/run-in-netns.sh, which sets HMC_IN_NETNS.
#pragma once

#include <limits.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace hmc::test_support {

/// Call first in main(). Returns false when the caller should go on and run its tests (already
/// inside the namespace, or only listing tests for ctest's discovery, which needs none).
/// Otherwise it replaces the process; if that fails it reports why and returns true, and the
/// caller should exit with 1.
inline bool reexec_in_netns(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--gtest_list_tests") == 0) return false;
  }
  if (std::getenv("HMC_IN_NETNS") != nullptr) return false;
  char self[PATH_MAX] = {};
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (n <= 0) {
    std::perror("readlink /proc/self/exe");
    return true;
  }
  std::string script = std::string(HMC_SOURCE_DIR) + "/tools/run-in-netns.sh";
  std::vector<char*> args;
  args.push_back(script.data());
  args.push_back(self);
  for (int i = 1; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  execv(script.c_str(), args.data());
  std::perror(("cannot run " + script).c_str());
  return true;
}

}  // namespace hmc::test_support
