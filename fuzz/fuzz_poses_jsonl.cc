// poses.jsonl of a tracker run as hmc-eval and hmc-oracle read it (pipeline/eval/oracle.h
// read_tracked_poses). Documented errors: std::runtime_error naming the file and line.
#include <stdexcept>

#include "fuzz_util.h"
#include "pipeline/eval/oracle.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = hmc::fuzz::write_temp("poses.jsonl", data, size);
  try {
    const hmc::pipeline::TrackedPoses poses = hmc::pipeline::read_tracked_poses(path);
    if (!poses.states.empty()) (void)poses.status(poses.states.begin()->first);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
