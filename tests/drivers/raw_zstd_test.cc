#include "drivers/recording/raw_zstd.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace hmc::drivers {
namespace {

cv::Mat random_image(int rows, int cols, int type, uint64_t seed) {
  cv::Mat m(rows, cols, type);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

TEST(RawZstd, RoundTripsColourGreyOddSizesAndViews) {
  RawZstdEncoder encoder(3);
  RawZstdDecoder decoder;
  std::vector<unsigned char> bytes;
  const cv::Mat big = random_image(50, 70, CV_8UC3, 3);
  const cv::Mat view = big(cv::Rect(3, 5, 31, 17));  // not continuous
  for (const cv::Mat& image : {random_image(48, 64, CV_8UC3, 1), random_image(7, 13, CV_8UC1, 2),
                               view, cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 200, 30))}) {
    encoder.encode(image, bytes);
    cv::Mat out;
    ASSERT_TRUE(decoder.decode(bytes.data(), bytes.size(), out));
    EXPECT_TRUE(same(out, image)) << image.cols << "x" << image.rows;
    const RawZstdHeader h = decoder.header(bytes.data(), bytes.size());
    EXPECT_TRUE(h.ok);
    EXPECT_EQ(h.width, image.cols);
    EXPECT_EQ(h.height, image.rows);
    EXPECT_EQ(h.channels, image.channels());
  }
  // A flat image compresses: the format is not raw pixels.
  EXPECT_LT(bytes.size(), 640u * 480u * 3u / 100u);
}

TEST(RawZstd, DecodingReusesTheImageBuffer) {
  RawZstdEncoder encoder;
  RawZstdDecoder decoder;
  std::vector<unsigned char> a, b;
  encoder.encode(random_image(48, 64, CV_8UC3, 1), a);
  encoder.encode(random_image(48, 64, CV_8UC3, 2), b);
  cv::Mat out;
  ASSERT_TRUE(decoder.decode(a.data(), a.size(), out));
  const uchar* data = out.data;
  ASSERT_TRUE(decoder.decode(b.data(), b.size(), out));
  EXPECT_EQ(out.data, data);
}

TEST(RawZstd, DamagedInputIsRefused) {
  RawZstdEncoder encoder;
  RawZstdDecoder decoder;
  std::vector<unsigned char> bytes;
  const cv::Mat image = random_image(32, 40, CV_8UC3, 5);
  encoder.encode(image, bytes);
  cv::Mat out;
  // Cut anywhere: never accepted.
  for (std::size_t n = 0; n < bytes.size(); n += 97) {
    EXPECT_FALSE(decoder.decode(bytes.data(), n, out)) << "cut at " << n;
  }
  EXPECT_FALSE(decoder.decode(bytes.data(), bytes.size() - 1, out));
  // A flipped byte in the data or the checksum.
  for (const std::size_t at : {bytes.size() / 2, bytes.size() - 2}) {
    std::vector<unsigned char> flipped = bytes;
    flipped[at] ^= 0x40;
    EXPECT_FALSE(decoder.decode(flipped.data(), flipped.size(), out)) << "flip at " << at;
  }
  // Trailing bytes after the frame.
  std::vector<unsigned char> longer = bytes;
  longer.push_back(0);
  EXPECT_FALSE(decoder.decode(longer.data(), longer.size(), out));
  // Not zstd at all; and the decoder still works afterwards.
  const unsigned char junk[] = "HMCR not compressed";
  EXPECT_FALSE(decoder.decode(junk, sizeof junk, out));
  EXPECT_FALSE(decoder.header(junk, sizeof junk).ok);
  ASSERT_TRUE(decoder.decode(bytes.data(), bytes.size(), out));
  EXPECT_TRUE(same(out, image));
}

TEST(RawZstd, TheHeaderOfALargeFileIsReadFromItsFirstBytes) {
  RawZstdEncoder encoder;
  std::vector<unsigned char> bytes;
  encoder.encode(random_image(480, 640, CV_8UC3, 9), bytes);  // blocks of 128 KiB
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("hmc-raw-zstd-test-" + std::to_string(::getpid()));
  std::ofstream(file, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  const RawZstdHeader h = read_raw_zstd_header(file.string());
  std::filesystem::remove(file);
  EXPECT_TRUE(h.ok);
  EXPECT_EQ(h.width, 640);
  EXPECT_EQ(h.height, 480);
  EXPECT_EQ(h.channels, 3);
  EXPECT_FALSE(read_raw_zstd_header("/nonexistent/x.raw.zst").ok);
}

TEST(RawZstd, RefusesWhatItCannotStore) {
  RawZstdEncoder encoder;
  std::vector<unsigned char> bytes;
  EXPECT_THROW(encoder.encode(cv::Mat(4, 4, CV_16UC1), bytes), std::invalid_argument);
  EXPECT_THROW(encoder.encode(cv::Mat(4, 4, CV_8UC4), bytes), std::invalid_argument);
  EXPECT_THROW(encoder.encode(cv::Mat(), bytes), std::invalid_argument);
  EXPECT_THROW(RawZstdEncoder(0), std::invalid_argument);
  EXPECT_THROW(RawZstdEncoder(20), std::invalid_argument);
}

}  // namespace
}  // namespace hmc::drivers
