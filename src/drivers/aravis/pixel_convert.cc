#include "drivers/aravis/pixel_convert.h"

#include <arv.h>

#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace hmc::drivers {

std::optional<CameraPixelFormat> pixel_format_from_name(std::string_view n) {
  if (n == "Mono8") return CameraPixelFormat::kMono8;
  if (n == "BayerRG8") return CameraPixelFormat::kBayerRG8;
  if (n == "BayerGB8") return CameraPixelFormat::kBayerGB8;
  if (n == "BayerGR8") return CameraPixelFormat::kBayerGR8;
  if (n == "BayerBG8") return CameraPixelFormat::kBayerBG8;
  if (n == "RGB8" || n == "RGB8Packed") return CameraPixelFormat::kRGB8;
  if (n == "BGR8" || n == "BGR8Packed") return CameraPixelFormat::kBGR8;
  return std::nullopt;
}

std::optional<CameraPixelFormat> pixel_format_from_code(uint32_t code) {
  switch (code) {
    case ARV_PIXEL_FORMAT_MONO_8:
      return CameraPixelFormat::kMono8;
    case ARV_PIXEL_FORMAT_BAYER_RG_8:
      return CameraPixelFormat::kBayerRG8;
    case ARV_PIXEL_FORMAT_BAYER_GB_8:
      return CameraPixelFormat::kBayerGB8;
    case ARV_PIXEL_FORMAT_BAYER_GR_8:
      return CameraPixelFormat::kBayerGR8;
    case ARV_PIXEL_FORMAT_BAYER_BG_8:
      return CameraPixelFormat::kBayerBG8;
    case ARV_PIXEL_FORMAT_RGB_8_PACKED:
      return CameraPixelFormat::kRGB8;
    case ARV_PIXEL_FORMAT_BGR_8_PACKED:
      return CameraPixelFormat::kBGR8;
    default:
      return std::nullopt;
  }
}

std::string_view pixel_format_name(CameraPixelFormat f) {
  switch (f) {
    case CameraPixelFormat::kMono8:
      return "Mono8";
    case CameraPixelFormat::kBayerRG8:
      return "BayerRG8";
    case CameraPixelFormat::kBayerGB8:
      return "BayerGB8";
    case CameraPixelFormat::kBayerGR8:
      return "BayerGR8";
    case CameraPixelFormat::kBayerBG8:
      return "BayerBG8";
    case CameraPixelFormat::kRGB8:
      return "RGB8";
    case CameraPixelFormat::kBGR8:
      return "BGR8";
  }
  return "?";
}

int processing_type(CameraPixelFormat f) {
  return f == CameraPixelFormat::kMono8 ? CV_8UC1 : CV_8UC3;
}

int pixel_format_bytes(CameraPixelFormat f) {
  return (f == CameraPixelFormat::kRGB8 || f == CameraPixelFormat::kBGR8) ? 3 : 1;
}

std::string_view supported_pixel_formats() {
  return "Mono8, BayerRG8, BayerGB8, BayerGR8, BayerBG8, RGB8, BGR8";
}

namespace {

// GenICam names a Bayer pattern by its first two pixels (row 0: R G for BayerRG); OpenCV names
// it by the second row's second and third pixels, so the names are swapped diagonally.
int demosaic_code(CameraPixelFormat f) {
  switch (f) {
    case CameraPixelFormat::kBayerRG8:
      return cv::COLOR_BayerBG2BGR;
    case CameraPixelFormat::kBayerGB8:
      return cv::COLOR_BayerGR2BGR;
    case CameraPixelFormat::kBayerGR8:
      return cv::COLOR_BayerGB2BGR;
    case CameraPixelFormat::kBayerBG8:
      return cv::COLOR_BayerRG2BGR;
    default:
      return -1;
  }
}

}  // namespace

void convert_to_processing(const uint8_t* data, std::size_t size, int width, int height,
                           CameraPixelFormat format, cv::Mat& out) {
  // An empty or negative size would reach OpenCV, which throws cv::Exception (cvtColor of an
  // empty image) or reads a negative extent; found by fuzz/fuzz_pixel_convert.cc.
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is not positive");
  }
  const std::size_t need = static_cast<std::size_t>(width) * height * pixel_format_bytes(format);
  if (data == nullptr || size < need) {
    throw std::invalid_argument("image buffer holds " + std::to_string(size) + " bytes, " +
                                std::to_string(width) + "x" + std::to_string(height) + " " +
                                std::string(pixel_format_name(format)) + " needs " +
                                std::to_string(need));
  }
  out.create(height, width, processing_type(format));
  auto* raw = const_cast<uint8_t*>(data);  // wrapped read-only below
  switch (format) {
    case CameraPixelFormat::kMono8:
      cv::Mat(height, width, CV_8UC1, raw).copyTo(out);
      break;
    case CameraPixelFormat::kRGB8:
      cv::cvtColor(cv::Mat(height, width, CV_8UC3, raw), out, cv::COLOR_RGB2BGR);
      break;
    case CameraPixelFormat::kBGR8:
      cv::Mat(height, width, CV_8UC3, raw).copyTo(out);
      break;
    default:
      cv::cvtColor(cv::Mat(height, width, CV_8UC1, raw), out, demosaic_code(format));
      break;
  }
}

}  // namespace hmc::drivers
