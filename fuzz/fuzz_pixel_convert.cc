// Camera pixel conversion (drivers/aravis/pixel_convert.h). The first 4 bytes choose the format
// and a small width and height; the rest is the raw image, of any length. Documented errors:
// std::invalid_argument when the buffer is too small for width x height.
#include <cstdint>
#include <opencv2/core.hpp>
#include <stdexcept>

#include "drivers/aravis/pixel_convert.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using hmc::drivers::CameraPixelFormat;
  if (size < 4) return 0;
  const auto format = static_cast<CameraPixelFormat>(data[0] % 7);
  // Sizes 0..64 (zero and one are edge cases for the Bayer neighbourhoods); the sign bit of
  // byte 3 makes the width negative, which the converter must refuse, not read.
  int width = data[1] % 65;
  const int height = data[2] % 65;
  if (data[3] & 0x80) width = -width;
  cv::Mat out;
  try {
    hmc::drivers::convert_to_processing(data + 4, size - 4, width, height, format, out);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
