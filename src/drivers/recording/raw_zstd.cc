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

RawZstdHeader parse_header(const unsigned char* h) {
  RawZstdHeader out;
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
  const std::size_t pixel_bytes = row_bytes * static_cast<std::size_t>(image.rows);
  raw_.resize(kHeaderBytes + pixel_bytes);
  std::memcpy(raw_.data(), kMagic.data(), kMagic.size());
  raw_[4] = kVersion;
  raw_[5] = static_cast<unsigned char>(image.channels());
  raw_[6] = raw_[7] = 0;
  put_u32(raw_.data() + 8, static_cast<uint32_t>(image.cols));
  put_u32(raw_.data() + 12, static_cast<uint32_t>(image.rows));
  for (int y = 0; y < image.rows; ++y) {
    std::memcpy(raw_.data() + kHeaderBytes + static_cast<std::size_t>(y) * row_bytes, image.ptr(y),
                row_bytes);
  }
  ZSTD_CCtx_setParameter(context_->cctx, ZSTD_c_compressionLevel, level_);
  ZSTD_CCtx_setParameter(context_->cctx, ZSTD_c_checksumFlag, 1);
  out.resize(ZSTD_compressBound(raw_.size()));
  const std::size_t n =
      ZSTD_compress2(context_->cctx, out.data(), out.size(), raw_.data(), raw_.size());
  if (ZSTD_isError(n)) {
    throw std::runtime_error(std::string("raw.zst: zstd failed: ") + ZSTD_getErrorName(n));
  }
  out.resize(n);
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
  ZSTD_DCtx_reset(context_->dctx, ZSTD_reset_session_only);
  std::array<unsigned char, kHeaderBytes> h{};
  ZSTD_inBuffer in{data, size, 0};
  ZSTD_outBuffer out{h.data(), h.size(), 0};
  while (out.pos < out.size && in.pos < in.size) {
    const std::size_t r = ZSTD_decompressStream(context_->dctx, &out, &in);
    if (ZSTD_isError(r)) return {};
    if (r == 0) break;  // the frame ended before a whole header
  }
  if (out.pos < out.size) return {};
  return parse_header(h.data());
}

bool RawZstdDecoder::decode(const unsigned char* data, std::size_t size, cv::Mat& image) {
  ZSTD_DCtx_reset(context_->dctx, ZSTD_reset_session_only);
  std::array<unsigned char, kHeaderBytes> h{};
  ZSTD_inBuffer in{data, size, 0};
  ZSTD_outBuffer out{h.data(), h.size(), 0};
  while (out.pos < out.size) {
    if (in.pos == in.size) return false;
    const std::size_t r = ZSTD_decompressStream(context_->dctx, &out, &in);
    if (ZSTD_isError(r) || r == 0) return false;
  }
  const RawZstdHeader header = parse_header(h.data());
  if (!header.ok) return false;
  image.create(header.height, header.width, header.channels == 3 ? CV_8UC3 : CV_8UC1);
  if (!image.isContinuous()) return false;
  // The pixels go straight into the image's buffer; the frame must end exactly after them.
  out = ZSTD_outBuffer{image.data, image.total() * image.elemSize(), 0};
  std::size_t r = 1;
  while (true) {
    r = ZSTD_decompressStream(context_->dctx, &out, &in);
    if (ZSTD_isError(r)) return false;
    if (r == 0) break;  // frame complete, checksum verified
    if (out.pos == out.size) {
      // The frame holds more than the header says (or only its checksum is left to read).
      unsigned char extra = 0;
      ZSTD_outBuffer spill{&extra, 1, 0};
      r = ZSTD_decompressStream(context_->dctx, &spill, &in);
      if (ZSTD_isError(r) || spill.pos != 0) return false;
      if (r == 0) break;
    }
    if (in.pos == in.size) return false;  // truncated
  }
  return out.pos == out.size && in.pos == in.size;
}

RawZstdHeader read_raw_zstd_header(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return {};
  std::array<unsigned char, 512> bytes{};
  const std::size_t n = std::fread(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  RawZstdDecoder decoder;
  return decoder.header(bytes.data(), n);
}

}  // namespace hmc::drivers
