// frames.csv of a recording (drivers/recording/frames_csv.h). Documented errors:
// std::runtime_error naming the file and line.
#include <stdexcept>

#include "drivers/recording/frames_csv.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = hmc::fuzz::write_temp("frames.csv", data, size);
  try {
    (void)hmc::drivers::read_frames_csv(path);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
