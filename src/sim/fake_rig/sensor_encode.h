// What a simulated camera's sensor sends: an image in the processing format (BGR8 or grey)
// encoded into a GenICam pixel format, the inverse of drivers/aravis/pixel_convert.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>

namespace hmc::sim {

/// Bytes per pixel of a PFNC pixel format code this encoder writes (Mono8, Mono16, Bayer*8,
/// RGB8, BGR8), or 0 if it does not know the format.
int encoded_bytes_per_pixel(uint32_t pfnc_code);

/// Writes `image` (CV_8UC3 BGR or CV_8UC1 grey) as `pfnc_code` into `out`, rows tightly
/// packed, `width` x `height` pixels: the image's top-left region, black where the image is
/// smaller. Bayer keeps, at each site, the channel the colour filter passes. Returns false
/// (and writes nothing) for an unknown format or when `capacity` is too small. Thread-safe.
bool encode_image(const cv::Mat& image, uint32_t pfnc_code, int width, int height, uint8_t* out,
                  std::size_t capacity);

}  // namespace hmc::sim
