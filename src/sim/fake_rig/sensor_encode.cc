#include "sim/fake_rig/sensor_encode.h"

#include <arv.h>

#include <algorithm>
#include <cstring>
#include <opencv2/imgproc.hpp>

namespace hmc::sim {

namespace {

// Channel (0 = B, 1 = G, 2 = R) that the filter at (x, y) passes, for a 2x2 pattern given by
// its four sites in reading order.
struct BayerTile {
  int site[4];
  int channel(int x, int y) const { return site[(y & 1) * 2 + (x & 1)]; }
};

bool bayer_tile(uint32_t code, BayerTile& tile) {
  switch (code) {
    case ARV_PIXEL_FORMAT_BAYER_RG_8:
      tile = {{2, 1, 1, 0}};
      return true;
    case ARV_PIXEL_FORMAT_BAYER_GB_8:
      tile = {{1, 0, 2, 1}};
      return true;
    case ARV_PIXEL_FORMAT_BAYER_GR_8:
      tile = {{1, 2, 0, 1}};
      return true;
    case ARV_PIXEL_FORMAT_BAYER_BG_8:
      tile = {{0, 1, 1, 2}};
      return true;
    default:
      return false;
  }
}

}  // namespace

int encoded_bytes_per_pixel(uint32_t code) {
  BayerTile tile{};
  if (code == ARV_PIXEL_FORMAT_MONO_8 || bayer_tile(code, tile)) return 1;
  if (code == ARV_PIXEL_FORMAT_MONO_16) return 2;
  if (code == ARV_PIXEL_FORMAT_RGB_8_PACKED || code == ARV_PIXEL_FORMAT_BGR_8_PACKED) return 3;
  return 0;
}

bool encode_image(const cv::Mat& image, uint32_t code, int width, int height, uint8_t* out,
                  std::size_t capacity) {
  const int bpp = encoded_bytes_per_pixel(code);
  const std::size_t need = static_cast<std::size_t>(width) * height * bpp;
  if (bpp == 0 || out == nullptr || capacity < need || width <= 0 || height <= 0) return false;
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) return false;
  const bool colour = image.channels() == 3;
  if (image.cols == width && image.rows == height && colour) {
    // Whole-image fast paths: the fake camera fills every frame on its streaming thread.
    if (code == ARV_PIXEL_FORMAT_RGB_8_PACKED || code == ARV_PIXEL_FORMAT_BGR_8_PACKED) {
      cv::Mat dst(height, width, CV_8UC3, out);
      if (code == ARV_PIXEL_FORMAT_RGB_8_PACKED) {
        cv::cvtColor(image, dst, cv::COLOR_BGR2RGB);
      } else {
        image.copyTo(dst);
      }
      return true;
    }
    if (code == ARV_PIXEL_FORMAT_MONO_8) {
      cv::Mat dst(height, width, CV_8UC1, out);
      cv::cvtColor(image, dst, cv::COLOR_BGR2GRAY);
      return true;
    }
  }
  std::memset(out, 0, need);
  const int w = std::min(width, image.cols);
  const int h = std::min(height, image.rows);
  BayerTile tile{};
  const bool bayer = bayer_tile(code, tile);
  for (int y = 0; y < h; ++y) {
    const uint8_t* src = image.ptr<uint8_t>(y);
    uint8_t* dst = out + static_cast<std::size_t>(y) * width * bpp;
    for (int x = 0; x < w; ++x) {
      const uint8_t* p = src + x * image.channels();
      // OpenCV's BGR2GRAY weights, so the fast path and this one agree to a grey level.
      const uint8_t grey =
          colour ? static_cast<uint8_t>((p[0] * 1868 + p[1] * 9617 + p[2] * 4899 + 8192) >> 14)
                 : p[0];
      if (bayer) {
        dst[x] = colour ? p[tile.channel(x, y)] : p[0];
      } else if (code == ARV_PIXEL_FORMAT_MONO_8) {
        dst[x] = grey;
      } else if (code == ARV_PIXEL_FORMAT_MONO_16) {
        dst[2 * x] = 0;  // little endian: the grey level in the high byte
        dst[2 * x + 1] = grey;
      } else {
        const bool rgb = code == ARV_PIXEL_FORMAT_RGB_8_PACKED;
        const uint8_t b = p[0];
        const uint8_t g = colour ? p[1] : p[0];
        const uint8_t r = colour ? p[2] : p[0];
        dst[3 * x + 0] = rgb ? r : b;
        dst[3 * x + 1] = g;
        dst[3 * x + 2] = rgb ? b : r;
      }
    }
  }
  return true;
}

}  // namespace hmc::sim
