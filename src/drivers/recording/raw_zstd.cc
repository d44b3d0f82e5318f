#include "drivers/recording/raw_zstd.h"

#include <zstd.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace hmc::drivers {
namespace {

constexpr std::size_t kHeaderBytes = 16;
// The header travels in a zstd skippable frame: its magic number, then its size.
constexpr uint32_t kSkippableMagic = 0x184D2A50;
constexpr std::size_t kPrefixBytes = 8 + kHeaderBytes;
constexpr std::array<unsigned char, 4> kMagic = {'H', 'M', 'C', 'R'};
constexpr unsigned char kVersion = 1;
// Images beyond this are not camera frames; refusing them bounds what a bad header allocates.
constexpr uint32_t kMaxSide = 1 << 15;

void put_u32(unsigned char* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}

uint32_t get_u32(const unsigned char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(p[i]) << (8 * i);
  return v;
}

RawZstdHeader parse_prefix(const unsigned char* data, std::size_t size) {
  RawZstdHeader out;
  if (size < kPrefixBytes || get_u32(data) != kSkippableMagic ||
      get_u32(data + 4) != kHeaderBytes) {
    return out;
  }
  const unsigned char* h = data + 8;
  if (std::memcmp(h, kMagic.data(), kMagic.size()) != 0 || h[4] != kVersion) return out;
  const int channels = h[5];
  const uint32_t width = get_u32(h + 8);
  const uint32_t height = get_u32(h + 12);
  if ((channels != 1 && channels != 3) || width == 0 || height == 0 || width > kMaxSide ||
      height > kMaxSide) {
    return out;
  }
  out.ok = true;
  out.width = static_cast<int>(width);
  out.height = static_cast<int>(height);
  out.channels = channels;
  return out;
}

}  // namespace

bool is_raw_zstd_path(std::string_view path) { return path.ends_with(kRawZstdSuffix); }

struct RawZstdEncoder::Context {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ~Context() { ZSTD_freeCCtx(cctx); }
};

RawZstdEncoder::RawZstdEncoder(int level) : context_(std::make_unique<Context>()), level_(level) {
  if (context_->cctx == nullptr) throw std::runtime_error("raw.zst: cannot create a zstd context");
  if (level < 1 || level > 19) {
    throw std::invalid_argument("raw.zst: the zstd level must be 1..19, got " +
                                std::to_string(level));
  }
}

RawZstdEncoder::~RawZstdEncoder() = default;

void RawZstdEncoder::encode(const cv::Mat& image, std::vector<unsigned char>& out) {
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3) || image.empty()) {
    throw std::invalid_argument("raw.zst: needs a non-empty 8-bit image of 1 or 3 channels");
  }
  const std::size_t row_bytes = static_cast<std::size_t>(image.cols) * image.elemSize();
  const unsigned char* pixels = image.data;
  if (!image.isContinuous()) {
    raw_.resize(row_bytes * static_cast<std::size_t>(image.rows));
    for (int y = 0; y < image.rows; ++y) {
      std::memcpy(raw_.data() + static_cast<std::size_t>(y) * row_bytes, image.ptr(y), row_bytes);
    }
    pixels = raw_.data();
  }
  const std::size_t pixel_bytes = row_bytes * static_cast<std::size_t>(image.rows);
  out.resize(kPrefixBytes + ZSTD_compressBound(pixel_bytes));
  unsigned char* p = out.data();
  put_u32(p, kSkippableMagic);
  put_u32(p + 4, kHeaderBytes);
  std::memcpy(p + 8, kMagic.data(), kMagic.size());
  p[12] = kVersion;
  p[13] = static_cast<unsigned char>(image.channels());
  p[14] = p[15] = 0;
  put_u32(p + 16, static_cast<uint32_t>(image.cols));
  put_u32(p + 20, static_cast<uint32_t>(image.rows));
  ZSTD_CCtx_reset(context_->cctx, ZSTD_reset_session_only);
  ZSTD_CCtx_setParameter(context_->cctx, ZSTD_c_compressionLevel, level_);
  ZSTD_CCtx_setParameter(context_->cctx, ZSTD_c_checksumFlag, 1);
  const std::size_t n = ZSTD_compress2(context_->cctx, p + kPrefixBytes, out.size() - kPrefixBytes,
                                       pixels, pixel_bytes);
  if (ZSTD_isError(n)) {
    throw std::runtime_error(std::string("raw.zst: zstd failed: ") + ZSTD_getErrorName(n));
  }
  out.resize(kPrefixBytes + n);
}

struct RawZstdDecoder::Context {
  ZSTD_DCtx* dctx = ZSTD_createDCtx();
  ~Context() { ZSTD_freeDCtx(dctx); }
};

RawZstdDecoder::RawZstdDecoder() : context_(std::make_unique<Context>()) {
  if (context_->dctx == nullptr) throw std::runtime_error("raw.zst: cannot create a zstd context");
}

RawZstdDecoder::~RawZstdDecoder() = default;

RawZstdHeader RawZstdDecoder::header(const unsigned char* data, std::size_t size) {
  return parse_prefix(data, size);
}

bool RawZstdDecoder::decode(const unsigned char* data, std::size_t size, cv::Mat& image) {
  const RawZstdHeader header = parse_prefix(data, size);
  if (!header.ok) return false;
  const unsigned char* frame = data + kPrefixBytes;
  const std::size_t frame_bytes = size - kPrefixBytes;
  const std::size_t pixel_bytes = static_cast<std::size_t>(header.width) *
                                  static_cast<std::size_t>(header.height) *
                                  static_cast<std::size_t>(header.channels);
  // Exactly one whole frame of exactly the header's pixels: a cut file or trailing bytes fail.
  if (ZSTD_getFrameContentSize(frame, frame_bytes) != pixel_bytes ||
      ZSTD_findFrameCompressedSize(frame, frame_bytes) != frame_bytes) {
    return false;
  }
  image.create(header.height, header.width, header.channels == 3 ? CV_8UC3 : CV_8UC1);
  const std::size_t n =
      ZSTD_decompressDCtx(context_->dctx, image.data, pixel_bytes, frame, frame_bytes);
  return !ZSTD_isError(n) && n == pixel_bytes;  // the checksum is verified by zstd
}

RawZstdHeader read_raw_zstd_header(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return {};
  std::array<unsigned char, kPrefixBytes> bytes{};
  const std::size_t n = std::fread(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  return parse_prefix(bytes.data(), n);
}

}  // namespace hmc::drivers
