// rig.yaml: the stereo calibration reader (model/calibration.h), from a file as the tools read
// it. Documented errors: std::runtime_error (config::ConfigError is one).
#include <stdexcept>

#include "fuzz_util.h"
#include "model/calibration.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = hmc::fuzz::write_temp("rig.yaml", data, size);
  try {
    const hmc::model::StereoCalibration calib = hmc::model::load_stereo_calibration(path);
    (void)calib.baseline();
    (void)hmc::model::format_stereo_calibration(calib);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
