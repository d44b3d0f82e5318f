// BVH motion files (sim/world/bvh.h): the text parser, then forward kinematics of the first and
// last frames of a file that parses. Documented errors: std::runtime_error naming the source
// and line (std::out_of_range is not documented, so it is a finding).
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/world/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const hmc::sim::Bvh bvh = hmc::sim::parse_bvh(text, "fuzz.bvh");
    std::vector<Eigen::Isometry3d> poses;
    if (bvh.frame_count() > 0) {
      bvh.forward_kinematics(0, 0.01, poses);
      bvh.forward_kinematics(bvh.frame_count() - 1, 0.01, poses);
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
