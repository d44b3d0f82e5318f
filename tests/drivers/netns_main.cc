// main() of the driver tests that talk to Aravis fake cameras: the tests run inside a private
// network namespace (tests/common/netns.h); listing them (ctest's discovery) needs none.
// HMC_TEST_DEBUG=1 turns on debug logging.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <cstdlib>

#include "../common/netns.h"

int main(int argc, char** argv) {
  if (hmc::test_support::reexec_in_netns(argc, argv)) return 1;
  if (std::getenv("HMC_TEST_DEBUG") != nullptr) spdlog::set_level(spdlog::level::debug);
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
