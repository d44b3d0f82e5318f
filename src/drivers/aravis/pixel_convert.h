// Conversion of camera pixel formats to the processing format (8-bit BGR). The inverse, for
// simulated cameras, lives in sim/fake_rig/sensor_encode.h.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string_view>

namespace hmc::drivers {

/// Camera pixel formats the driver converts to BGR8.
enum class CameraPixelFormat { kMono8, kBayerRG8, kBayerGB8, kBayerGR8, kBayerBG8, kRGB8, kBGR8 };

/// From a GenICam name ("Mono8", "BayerRG8", "RGB8Packed", ...); nullopt if unsupported.
std::optional<CameraPixelFormat> pixel_format_from_name(std::string_view genicam_name);
/// From a PFNC/GEV pixel format code (ArvPixelFormat); nullopt if unsupported.
std::optional<CameraPixelFormat> pixel_format_from_code(uint32_t code);
/// The GenICam name, e.g. "BayerRG8".
std::string_view pixel_format_name(CameraPixelFormat format);
/// Bytes per pixel of the raw format.
int pixel_format_bytes(CameraPixelFormat format);
/// Comma-separated names of the supported formats, for messages.
std::string_view supported_pixel_formats();

/// OpenCV type of the processing image for a camera format: CV_8UC1 for Mono8 (StereoFrame
/// carries grey images from mono cameras as they are), CV_8UC3 (BGR) otherwise.
int processing_type(CameraPixelFormat format);

/// Converts a raw image (tightly packed rows) into `out` (BGR8, or grey for Mono8), which is
/// reallocated only if its size or type differ, so a pool of preallocated Mats is reused. Bayer
/// is demosaiced bilinearly. Throws std::invalid_argument if width or height is not positive
/// or `size` is too small for width x height. Thread-safe.
void convert_to_processing(const uint8_t* data, std::size_t size, int width, int height,
                           CameraPixelFormat format, cv::Mat& out);

}  // namespace hmc::drivers
