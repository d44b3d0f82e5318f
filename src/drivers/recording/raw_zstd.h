// The recording's fast lossless image format, `.raw.zst`: a 16-byte header in a zstd skippable
// frame, then one zstd frame (with content size and checksum) of the pixels row by row, as
// cv::Mat stores them (BGR8 or grey8). `zstd -d` unpacks the pixels (it skips the header). It
// decodes several times faster than PNG, so a replay is not paced by its decoder
// (bench/recording_bench.cc), at the cost of larger files.
//
// Layout, little-endian: 0x184D2A50 and 16 (the skippable frame's magic and size); the header:
// "HMCR", version 1 (1 byte), channels 1 or 3 (1 byte), two zero bytes, width and height in
// pixels (4 bytes each); then the zstd frame of width * height * channels bytes.
//
// Thread-compatible: an encoder or decoder object is used by one thread at a time (each holds
// a zstd context and reuses it, so nothing is allocated per image once sizes settle).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace hmc::drivers {

/// File name ending of the format.
inline constexpr std::string_view kRawZstdSuffix = ".raw.zst";

/// True when `path` names a `.raw.zst` image.
bool is_raw_zstd_path(std::string_view path);

/// What a `.raw.zst` header says; ok false when the bytes are not one.
struct RawZstdHeader {
  bool ok = false;
  int width = 0;
  int height = 0;
  int channels = 0;
};

class RawZstdEncoder {
 public:
  /// `level`: zstd compression level, 1 (fastest) to 19.
  explicit RawZstdEncoder(int level = 1);
  ~RawZstdEncoder();
  RawZstdEncoder(const RawZstdEncoder&) = delete;
  RawZstdEncoder& operator=(const RawZstdEncoder&) = delete;

  /// Encodes an 8-bit, 1- or 3-channel image into `out` (resized). Throws
  /// std::invalid_argument for another image type and std::runtime_error if zstd fails.
  void encode(const cv::Mat& image, std::vector<unsigned char>& out);

 private:
  struct Context;
  std::unique_ptr<Context> context_;
  int level_;
  std::vector<unsigned char> raw_;  ///< the pixels of a non-continuous image, reused
};

class RawZstdDecoder {
 public:
  RawZstdDecoder();
  ~RawZstdDecoder();
  RawZstdDecoder(const RawZstdDecoder&) = delete;
  RawZstdDecoder& operator=(const RawZstdDecoder&) = delete;

  /// Decodes `size` bytes into `out` (reusing its buffer when the size and type match). False
  /// for anything that is not one whole, intact image of this format (bad header, truncated,
  /// checksum mismatch, trailing bytes): `out` is then unspecified.
  bool decode(const unsigned char* data, std::size_t size, cv::Mat& out);
  /// Reads only the header from the first bytes of a file (24 are enough).
  RawZstdHeader header(const unsigned char* data, std::size_t size);

 private:
  struct Context;
  std::unique_ptr<Context> context_;
};

/// Reads the header of a `.raw.zst` file (ok false when unreadable or not one).
RawZstdHeader read_raw_zstd_header(const std::string& path);

}  // namespace hmc::drivers
