// truth.csv of a recording (drivers/recording/truth_csv.h). Documented errors:
// std::runtime_error naming the file and line.
#include <stdexcept>

#include "drivers/recording/truth_csv.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = hmc::fuzz::write_temp("truth.csv", data, size);
  try {
    const auto rows = hmc::drivers::read_truth_csv(path);
    if (!rows.empty()) (void)hmc::drivers::find_truth(rows, rows.back().seq);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
