// poses.jsonl of a tracker run through its one reader (pipeline/eval/pose_reader.h read_poses),
// with every field required as hmc-eval and the live scoring read it, then with only `seq` as
// the oracle reads hand-written files. Documented errors: std::runtime_error "FILE:LINE: ...".
#include <stdexcept>

#include "fuzz_util.h"
#include "pipeline/eval/pose_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = hmc::fuzz::write_temp("poses.jsonl", data, size);
  try {
    (void)hmc::pipeline::read_poses(path);
  } catch (const std::runtime_error&) {
  }
  try {
    (void)hmc::pipeline::read_poses(path, hmc::pipeline::PoseFields{false, false, false, false});
  } catch (const std::runtime_error&) {
  }
  return 0;
}
