// Parts of the Aravis driver that need no camera: clock mapping, pixel conversion, rig config.
#include <arv.h>
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "drivers/aravis/aravis_config.h"
#include "drivers/aravis/clock_mapper.h"
#include "drivers/aravis/pixel_convert.h"
#include "sim/fake_rig/sensor_encode.h"

namespace hmc::drivers {
namespace {

TEST(DeviceClockMapper, FollowsOffsetAndDriftThroughJitteryArrivals) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> latency_ms(0.2, 1.2);
  DeviceClockMapper mapper;
  const double drift = 200e-6;  // the host clock runs 200 ppm fast
  const int64_t device0 = 1'797'000'000'000'000'000;
  const int64_t host0 = 5'000'000'000;
  double worst_ms = 0.0;
  for (int i = 0; i < 1800; ++i) {  // one minute at 30 Hz
    const int64_t device = device0 + int64_t{i} * 33'333'333;
    const int64_t host_exposure =
        host0 + static_cast<int64_t>(static_cast<double>(device - device0) * (1.0 + drift));
    const int64_t arrival = host_exposure + static_cast<int64_t>(latency_ms(rng) * 1e6);
    const int64_t mapped = mapper.update(device, arrival);
    if (i >= 450) worst_ms = std::max(worst_ms, std::abs(mapped - host_exposure) / 1e6);
  }
  // A fixed offset would be 12 ms off after a minute; the mapper stays near the least delay.
  EXPECT_LT(worst_ms, 0.6);
  EXPECT_NEAR(mapper.drift_ppm(), 200.0, 40.0);
  mapper.reset();
  EXPECT_EQ(mapper.samples(), 0);
}

cv::Mat colour_ramp(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uint8_t>(40 + x * 2), static_cast<uint8_t>(60 + y * 2),
                    static_cast<uint8_t>(200 - x - y));
    }
  }
  return image;
}

TEST(PixelConvert, Rgb8AndBgr8AreExactAndMono8StaysGrey) {
  const cv::Mat bgr = colour_ramp(32, 24);
  std::vector<uint8_t> raw(32 * 24 * 3);
  cv::Mat out;
  ASSERT_TRUE(
      sim::encode_image(bgr, ARV_PIXEL_FORMAT_RGB_8_PACKED, 32, 24, raw.data(), raw.size()));
  convert_to_processing(raw.data(), raw.size(), 32, 24, CameraPixelFormat::kRGB8, out);
  EXPECT_EQ(cv::norm(out, bgr, cv::NORM_INF), 0.0);
  ASSERT_TRUE(
      sim::encode_image(bgr, ARV_PIXEL_FORMAT_BGR_8_PACKED, 32, 24, raw.data(), raw.size()));
  convert_to_processing(raw.data(), raw.size(), 32, 24, CameraPixelFormat::kBGR8, out);
  EXPECT_EQ(cv::norm(out, bgr, cv::NORM_INF), 0.0);
  ASSERT_TRUE(sim::encode_image(bgr, ARV_PIXEL_FORMAT_MONO_8, 32, 24, raw.data(), raw.size()));
  convert_to_processing(raw.data(), 32 * 24, 32, 24, CameraPixelFormat::kMono8, out);
  EXPECT_EQ(out.type(), CV_8UC1);
  EXPECT_EQ(out.at<uint8_t>(5, 7), raw[5 * 32 + 7]);
}

TEST(PixelConvert, EveryBayerPatternDemosaicsBackToItsColours) {
  const cv::Mat bgr = colour_ramp(64, 48);
  const std::pair<uint32_t, CameraPixelFormat> patterns[] = {
      {ARV_PIXEL_FORMAT_BAYER_RG_8, CameraPixelFormat::kBayerRG8},
      {ARV_PIXEL_FORMAT_BAYER_GB_8, CameraPixelFormat::kBayerGB8},
      {ARV_PIXEL_FORMAT_BAYER_GR_8, CameraPixelFormat::kBayerGR8},
      {ARV_PIXEL_FORMAT_BAYER_BG_8, CameraPixelFormat::kBayerBG8},
  };
  std::vector<uint8_t> raw(64 * 48);
  for (const auto& [code, format] : patterns) {
    SCOPED_TRACE(std::string(pixel_format_name(format)));
    ASSERT_TRUE(sim::encode_image(bgr, code, 64, 48, raw.data(), raw.size()));
    cv::Mat out;
    convert_to_processing(raw.data(), raw.size(), 64, 48, format, out);
    ASSERT_EQ(out.type(), CV_8UC3);
    // Bilinear demosaicing of a smooth ramp is close inside the border; a swapped pattern
    // would exchange red and blue and miss by far more.
    const cv::Rect inner(4, 4, 56, 40);
    cv::Mat diff;
    cv::absdiff(out(inner), bgr(inner), diff);
    const cv::Scalar mean = cv::mean(diff);
    EXPECT_LT(std::max({mean[0], mean[1], mean[2]}), 4.0);
  }
}

TEST(PixelConvert, ShortBufferIsRejected) {
  std::vector<uint8_t> raw(10);
  cv::Mat out;
  EXPECT_THROW(
      convert_to_processing(raw.data(), raw.size(), 32, 24, CameraPixelFormat::kMono8, out),
      std::invalid_argument);
  EXPECT_FALSE(pixel_format_from_name("YUV422_8"));
  EXPECT_EQ(pixel_format_from_name("RGB8Packed"), CameraPixelFormat::kRGB8);
}

// Found by fuzz/fuzz_pixel_convert.cc: a zero width reached cv::cvtColor, whose cv::Exception is
// not the documented error.
TEST(PixelConvert, EmptyOrNegativeSizeIsRejected) {
  std::vector<uint8_t> raw(64);
  cv::Mat out;
  for (const auto format : {CameraPixelFormat::kMono8, CameraPixelFormat::kRGB8,
                            CameraPixelFormat::kBGR8, CameraPixelFormat::kBayerRG8}) {
    EXPECT_THROW(convert_to_processing(raw.data(), raw.size(), 0, 4, format, out),
                 std::invalid_argument);
    EXPECT_THROW(convert_to_processing(raw.data(), raw.size(), 4, 0, format, out),
                 std::invalid_argument);
    EXPECT_THROW(convert_to_processing(raw.data(), raw.size(), -4, 0, format, out),
                 std::invalid_argument);
  }
}

std::string message_of(const std::string& yaml) {
  try {
    parse_aravis_rig(yaml, "rig.yaml");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(AravisRigConfig, ReadsCamerasAndSync) {
  const AravisRigConfig rig = parse_aravis_rig(
      "left: {width: 320, source: {kind: gige, serial: LEFT01, pixel_format: RGB8}}\n"
      "right: {width: 320, source: {address: 127.0.0.2, resend: never}}\n"
      "sync: {mode: software_trigger, tolerance_ms: 3, frame_rate_hz: 15}\n",
      "rig.yaml");
  EXPECT_EQ(rig.left.serial, "LEFT01");
  ASSERT_TRUE(rig.right);
  EXPECT_EQ(rig.right->address, "127.0.0.2");
  EXPECT_EQ(rig.right->resend, ResendPolicy::kNever);
  EXPECT_EQ(rig.sync.mode, SyncMode::kSoftwareTrigger);
  EXPECT_EQ(rig.sync.effective_pair_by(), PairBy::kTriggerId);
  EXPECT_DOUBLE_EQ(rig.sync.frame_rate_hz, 15.0);
}

TEST(AravisRigConfig, RigNamingOneCameraTwiceNamesTheCamera) {
  const std::string msg = message_of(
      "left: {source: {serial: CAM7}}\nright: {source: {serial: CAM7, address: 10.0.0.2}}\n");
  EXPECT_NE(msg.find("same device"), std::string::npos) << msg;
  EXPECT_NE(msg.find("CAM7"), std::string::npos) << msg;
}

TEST(AravisRigConfig, BadEntriesNameFileCameraAndKey) {
  std::string msg = message_of(
      "left: {source: {serial: A1, pixel_format: YUV422}}\n"
      "right: {source: {serial: B1}}\n");
  EXPECT_NE(msg.find("left.source"), std::string::npos) << msg;
  EXPECT_NE(msg.find("YUV422"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Mono8"), std::string::npos) << msg;  // says what is allowed

  msg = message_of("left: {source: {serail: A1}}\nright: {source: {serial: B1}}\n");
  EXPECT_NE(msg.find("serail"), std::string::npos) << msg;

  msg = message_of("left: {source: {serial: A1}}\nright: {width: 640}\n");
  EXPECT_NE(msg.find("right camera has no 'source'"), std::string::npos) << msg;

  msg = message_of("left: {source: {kind: gige}}\nright: {source: {serial: B1}}\n");
  EXPECT_NE(msg.find("serial, user_id or address"), std::string::npos) << msg;

  msg = message_of(
      "left: {source: {serial: A1}}\nright: {source: {serial: B1}}\n"
      "sync: {mode: genlock}\n");
  EXPECT_NE(msg.find("genlock"), std::string::npos) << msg;

  msg = message_of(
      "left: {source: {serial: A1}}\nright: {source: {serial: B1}}\n"
      "sync: {frame_rate_hz: 2, lost_timeout_ms: 500}\n");
  EXPECT_NE(msg.find("lost_timeout_ms"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(sync)"), std::string::npos) << msg;
}

}  // namespace
}  // namespace hmc::drivers
