// Parts of the Aravis driver that need no camera: clock mapping, pixel conversion, rig config.
#include <arv.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

#include "drivers/aravis/aravis_config.h"
#include "drivers/aravis/clock_mapper.h"
#include "drivers/aravis/pixel_convert.h"
#include "sim/fake_rig/fake_rig.h"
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

// Two cameras as the fake rig's imperfect ones: device clocks 3 s ahead and 2 s behind the
// host, +100 and -100 ppm, 200 us of Gaussian jitter on each stamp, 5 % of the frames never
// arriving, and arrivals 0.2-1.2 ms after the exposure with a 15 ms stall now and then. Each
// mapped stamp must stay near its true exposure time, and the two cameras' stamps of one
// exposure near each other, over three minutes.
TEST(DeviceClockMapper, HoldsOffsetHundredPpmDriftJitterAndDropsOnTwoCameras) {
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> latency_ms(0.2, 1.2);
  std::normal_distribution<double> jitter_ns(0.0, 200'000.0);
  std::bernoulli_distribution dropped(0.05);
  std::bernoulli_distribution stalled(0.01);
  const std::array<int64_t, 2> offset_ns{3'000'000'000, -2'000'000'000};
  const std::array<double, 2> drift{100e-6, -100e-6};
  std::array<DeviceClockMapper, 2> mappers;
  const int64_t host0 = 7'000'000'000;
  const int64_t period = 33'333'333;
  double sum_abs_us = 0.0, worst_us = 0.0, worst_pair_us = 0.0;
  int scored = 0;
  for (int i = 0; i < 5400; ++i) {
    const int64_t host_exposure = host0 + int64_t{i} * period;
    std::array<int64_t, 2> mapped{};
    std::array<bool, 2> got{};
    for (int c = 0; c < 2; ++c) {
      const double jitter = jitter_ns(rng);
      const bool drop = dropped(rng);
      const double late_ms = latency_ms(rng) + (stalled(rng) ? 15.0 : 0.0);
      if (drop) continue;
      const int64_t device =
          host_exposure + offset_ns[c] +
          static_cast<int64_t>(static_cast<double>(host_exposure - host0) * drift[c] + jitter);
      const int64_t arrival = host_exposure + static_cast<int64_t>(late_ms * 1e6);
      mapped[c] = mappers[c].update(device, arrival);
      got[c] = true;
      if (i >= 300) {  // after ten seconds, once the drift is fitted
        const double e_us = std::abs(static_cast<double>(mapped[c] - host_exposure)) / 1e3;
        sum_abs_us += e_us;
        worst_us = std::max(worst_us, e_us);
        ++scored;
      }
    }
    if (i >= 300 && got[0] && got[1]) {
      worst_pair_us =
          std::max(worst_pair_us, std::abs(static_cast<double>(mapped[0] - mapped[1])) / 1e3);
    }
  }
  const double mean_us = sum_abs_us / scored;
  std::printf(
      "mapping error: mean |e| %.1f us, max |e| %.1f us; left-right max %.1f us; "
      "drift %.1f / %.1f ppm\n",
      mean_us, worst_us, worst_pair_us, mappers[0].drift_ppm(), mappers[1].drift_ppm());
  // Unmapped the stamps are seconds off; a fixed offset fitted at the start would be 18 ms
  // off after three minutes. What remains is the stamp's own jitter and the least latency.
  EXPECT_LT(mean_us, 400.0);
  EXPECT_LT(worst_us, 1500.0);
  EXPECT_LT(worst_pair_us, 1800.0);  // well inside a 5 ms pairing tolerance
  // The host runs 100 ppm slow against the first device clock, fast against the second.
  EXPECT_NEAR(mappers[0].drift_ppm(), -100.0, 20.0);
  EXPECT_NEAR(mappers[1].drift_ppm(), 100.0, 20.0);
}

TEST(FakeRigConfig, CameraFaultsAreReadAndCheckedNamingTheField) {
  const auto rig = config::load_string<sim::FakeRigConfig>(
      "left_faults: {clock_offset_ns: 3000000000, clock_drift_ppm: 100, timestamp_jitter_ns: "
      "200000, drop_probability: 0.05}\nright_faults: {clock_drift_ppm: -100}\nfaults_seed: 7\n");
  EXPECT_EQ(rig.left_faults.clock_offset_ns, 3'000'000'000);
  EXPECT_DOUBLE_EQ(rig.right_faults.clock_drift_ppm, -100.0);
  EXPECT_EQ(rig.faults_seed, 7u);
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string msg = message(
      [] { config::load_string<sim::FakeRigConfig>("right_faults: {clock_drift_ppm: 5000}\n"); });
  EXPECT_NE(msg.find("right_faults.clock_drift_ppm"), std::string::npos) << msg;
  // Faults set in code get the same check from validate().
  sim::FakeRigConfig in_code;
  in_code.left_faults.drop_probability = 1.5;
  msg = message([&] { in_code.validate(); });
  EXPECT_NE(msg.find("left_faults.drop_probability"), std::string::npos) << msg;
  in_code.left_faults.drop_probability = 0.0;
  in_code.right_faults.timestamp_jitter_ns = std::nan("");
  msg = message([&] { in_code.validate(); });
  EXPECT_NE(msg.find("right_faults.timestamp_jitter_ns"), std::string::npos) << msg;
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
