// AravisStereo against real peers: two Aravis fake GigE Vision cameras (real GVCP and GVSP
// over UDP) on 127.0.0.1 and 127.0.0.2, in a private network namespace. main() re-executes
// this binary under tools/run-in-netns.sh, so every run (and every test ctest starts) gets its
// own namespace and nothing touches the host's network.
#include <arv.h>
#include <gtest/gtest.h>
#include <limits.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/clock.h"
#include "drivers/aravis/aravis_stereo.h"
#include "drivers/recording/recorder.h"
#include "drivers/recording/replay_source.h"
#include "model/calibration.h"
#include "sim/fake_rig/fake_rig.h"
#include "sim/fake_rig/sensor_encode.h"

namespace hmc::drivers {
namespace {

using std::chrono::milliseconds;

constexpr int kWidth = 320;
constexpr int kHeight = 240;
constexpr int kServed = 12;

model::StereoCalibration calibration(int width, int height) {
  model::StereoCalibration c = model::default_stereo_calibration();
  c.left.width = c.right.width = width;
  c.left.height = c.right.height = height;
  return c;
}

// Left by serial (through discovery), right by address: both ways of naming a camera.
AravisRigConfig rig_config(SyncMode mode, const std::string& pixel_format) {
  AravisRigConfig rig;
  rig.left.serial = "LEFT01";
  rig.left.pixel_format = pixel_format;
  CameraSourceConfig right;
  right.address = "127.0.0.2";
  right.pixel_format = pixel_format;
  rig.right = right;
  rig.sync.mode = mode;
  rig.sync.frame_rate_hz = 30.0;
  rig.sync.tolerance_ms = 5.0;
  return rig;
}

bool equal(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

// Index of the served frame `image` is, or -1.
int served_index(const std::vector<cv::Mat>& served, const cv::Mat& image) {
  for (std::size_t k = 0; k < served.size(); ++k) {
    if (equal(served[k], image)) return static_cast<int>(k);
  }
  return -1;
}

// What a Mono8 camera delivers for a served BGR frame.
std::vector<cv::Mat> as_mono8(const std::vector<cv::Mat>& served) {
  std::vector<cv::Mat> out;
  for (const cv::Mat& bgr : served) {
    cv::Mat grey(bgr.rows, bgr.cols, CV_8UC1);
    sim::encode_image(bgr, ARV_PIXEL_FORMAT_MONO_8, bgr.cols, bgr.rows, grey.data, grey.total());
    out.push_back(grey);
  }
  return out;
}

struct CaptureResult {
  int pairs = 0;
  double seconds = 0.0;      // host time the capture took
  int wrong_pixels = 0;      // a side equal to no served frame
  int mixed = 0;             // left and right from different served frames
  int out_of_tolerance = 0;  // |t_left - t_right| above the tolerance
  bool seq_increasing = true;
};

// Takes `pairs` pairs from the driver and checks each. The tests count pairs, never time:
// a loaded machine takes longer for them, and `hang_bound` (only reached if the driver stops
// delivering) ends the capture early so that the count assertions fail instead of ctest's
// timeout.
CaptureResult capture(AravisStereo& stereo, int pairs, milliseconds hang_bound,
                      const std::vector<cv::Mat>& left, const std::vector<cv::Mat>& right,
                      double tolerance_ms) {
  CaptureResult r;
  StereoFrame frame;
  const int64_t start = monotonic_now_ns();
  const int64_t end = start + hang_bound.count() * 1'000'000;
  uint64_t last_seq = 0;
  while (r.pairs < pairs && monotonic_now_ns() < end && stereo.next(frame)) {
    if (r.pairs > 0 && frame.seq <= last_seq) r.seq_increasing = false;
    last_seq = frame.seq;
    ++r.pairs;
    const int l = served_index(left, frame.left);
    const int rr = served_index(right, frame.right);
    if (l < 0 || rr < 0) ++r.wrong_pixels;
    if (l >= 0 && rr >= 0 && l != rr) ++r.mixed;
    if (std::getenv("HMC_TEST_DEBUG") != nullptr && (r.pairs < 4 || l != rr)) {
      std::printf("pair %llu: served %d | %d, dt %.2f ms\n",
                  static_cast<unsigned long long>(frame.seq), l, rr,
                  (frame.t_left_ns - frame.t_right_ns) / 1e6);
    }
    if (std::abs(frame.t_left_ns - frame.t_right_ns) > tolerance_ms * 1e6) ++r.out_of_tolerance;
  }
  r.seconds = static_cast<double>(monotonic_now_ns() - start) * 1e-9;
  return r;
}

// Polls `done` until it holds or `hang_bound` passes (which only a hang should reach).
bool wait_until(const std::function<bool()>& done, milliseconds hang_bound) {
  const int64_t end = monotonic_now_ns() + hang_bound.count() * 1'000'000;
  while (!done()) {
    if (monotonic_now_ns() >= end) return false;
    std::this_thread::sleep_for(milliseconds(10));
  }
  return true;
}

constexpr milliseconds kHangBound(60'000);

// Host-clock pairing maps each camera's clock through frame arrival times; on a loaded
// two-core machine the fake cameras' send latencies differ by up to ~10 ms, so the tolerance
// is 12 ms here (still far below the 33 ms between frames: a wrong pair would show).
// The rig's own count of ticks both cameras served is the reference: every one of them is
// paired, whatever rate a loaded machine let the fake cameras keep.
TEST(AravisStereoLive, Pairs150FramesAt30FpsWithTheServedPixels) {
  sim::FakeRig rig(sim::make_test_pattern_frames(kWidth, kHeight, kServed), {});
  AravisRigConfig config = rig_config(SyncMode::kTimestamp, "RGB8");
  config.sync.tolerance_ms = 12.0;
  AravisStereo stereo(calibration(kWidth, kHeight), config);
  // Start-up (one camera opens after the other, clock mappings settle) is not the steady
  // state measured here.
  capture(stereo, 15, kHangBound, rig.frames().left, rig.frames().right, 12.0);
  const uint64_t left_before = stereo.health(0).frames;
  const uint64_t right_before = stereo.health(1).frames;
  const uint64_t out_before = stereo.stats().frames_out;
  const uint64_t served_before = rig.pairs_served();
  // A UDP stream socket gets its full size only when the first frame arrives, so a loaded
  // machine may drop part of that first burst; frames after it must be complete but for a few.
  const uint64_t incomplete_before =
      stereo.health(0).stats.incomplete + stereo.health(1).stats.incomplete;
  const CaptureResult r =
      capture(stereo, 150, kHangBound, rig.frames().left, rig.frames().right, 12.0);
  const CameraHealth left = stereo.health(0);
  const CameraHealth right = stereo.health(1);
  const uint64_t left_frames = left.frames - left_before;
  const uint64_t right_frames = right.frames - right_before;
  const uint64_t offered = rig.pairs_served() - served_before;
  RecordProperty("pairs", r.pairs);
  RecordProperty("left_frames", static_cast<int>(left_frames));
  RecordProperty("right_frames", static_cast<int>(right_frames));
  std::printf(
      "pairs %d of %llu served in %.1f s (left %llu, right %llu frames), unmatched %llu\n%s\n",
      r.pairs, static_cast<unsigned long long>(offered), r.seconds,
      static_cast<unsigned long long>(left_frames), static_cast<unsigned long long>(right_frames),
      static_cast<unsigned long long>(stereo.unmatched()), stereo.stats().detail.c_str());
  EXPECT_EQ(r.pairs, 150);
  EXPECT_GE(r.pairs, 0.99 * static_cast<double>(offered) - 2);  // the last may be in flight
  EXPECT_EQ(r.wrong_pixels, 0);
  EXPECT_EQ(r.mixed, 0);
  EXPECT_EQ(r.out_of_tolerance, 0);
  EXPECT_TRUE(r.seq_increasing);
  // A socket buffer smaller than a frame (230 kB) loses packets of nearly every frame; a
  // loaded machine that starves the receiving thread now and then loses a packet of a few.
  EXPECT_LE(left.stats.incomplete + right.stats.incomplete - incomplete_before,
            (left_frames + right_frames) / 100);
  EXPECT_EQ(stereo.stats().frames_out - out_before, static_cast<uint64_t>(r.pairs));
}

// Cameras with synchronised clocks (the fake cameras share the host's real-time clock, as
// PTP-synchronised cameras share one) pair on raw device timestamps with a tight tolerance.
TEST(AravisStereoLive, PairsOnSynchronisedDeviceClocks) {
  sim::FakeRig rig(sim::make_test_pattern_frames(kWidth, kHeight, kServed), {});
  AravisRigConfig config = rig_config(SyncMode::kTimestamp, "RGB8");
  config.sync.pair_clock = PairClock::kDevice;
  config.sync.tolerance_ms = 5.0;
  AravisStereo stereo(calibration(kWidth, kHeight), config);
  capture(stereo, 10, kHangBound, rig.frames().left, rig.frames().right, 5.0);
  const uint64_t served_before = rig.pairs_served();
  const CaptureResult r =
      capture(stereo, 60, kHangBound, rig.frames().left, rig.frames().right, 5.0);
  const uint64_t served = rig.pairs_served() - served_before;
  std::printf("device-clock pairs %d of %llu served in %.1f s\n", r.pairs,
              static_cast<unsigned long long>(served), r.seconds);
  EXPECT_EQ(r.pairs, 60);
  EXPECT_GE(r.pairs, 0.99 * static_cast<double>(served) - 2);
  EXPECT_EQ(r.wrong_pixels, 0);
  EXPECT_EQ(r.mixed, 0);
}

// The fake rig names a triggered fill by its time (the two cameras' fills of one trigger
// within 0.45 periods), and a fake camera that polls for its trigger too late loses it. At
// 20 Hz a loaded machine did both (fills 25-50 ms apart); at 5 Hz the two fills of a trigger
// would have to be 90 ms apart, or a camera held for 200 ms, before the rig got it wrong.
TEST(AravisStereoLive, SoftwareTriggerPairsByTriggerId) {
  constexpr double kTriggerHz = 5.0;
  sim::FakeRigConfig fake;
  fake.frame_rate_hz =
      kTriggerHz;  // the trigger rate, so the rig knows which fills belong together
  sim::FakeRig rig(sim::make_test_pattern_frames(kWidth, kHeight, kServed), fake);
  AravisRigConfig config = rig_config(SyncMode::kSoftwareTrigger, "RGB8");
  config.sync.frame_rate_hz = kTriggerHz;
  AravisStereo stereo(calibration(kWidth, kHeight), config);
  // A fake camera may answer its very first trigger late; the pairing settles in a few frames.
  capture(stereo, 3, kHangBound, rig.frames().left, rig.frames().right, 1000.0);
  const uint64_t served_before = rig.frames_served(0);
  const CaptureResult r =
      capture(stereo, 20, kHangBound, rig.frames().left, rig.frames().right, 1000.0);
  const uint64_t served = rig.frames_served(0) - served_before;
  std::printf("triggered pairs %d in %.1f s, left served %llu (in all %llu / %llu)\n", r.pairs,
              r.seconds, static_cast<unsigned long long>(served),
              static_cast<unsigned long long>(rig.frames_served(0)),
              static_cast<unsigned long long>(rig.frames_served(1)));
  EXPECT_EQ(r.pairs, 20);
  // The cameras fire on triggers, not free-running at the rig's default 30 Hz: no more frames
  // than triggers in the time the capture took (a slow machine only sends fewer), and each
  // of them is paired (the capture may end with one in flight, and one trigger's fill may
  // straddle its start).
  EXPECT_LE(static_cast<double>(served), kTriggerHz * r.seconds + 2.0);
  EXPECT_LE(served, static_cast<uint64_t>(r.pairs) + 2);
  EXPECT_EQ(r.wrong_pixels, 0);
  EXPECT_EQ(r.mixed, 0);
}

// The fake rig serving a recording (written by Recorder, read back by ReplaySource): the
// driver delivers exactly the recording's images, both sides from the same recording frame.
TEST(AravisStereoLive, ServesARecordingPixelForPixel) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hmc_aravis_rec_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const model::StereoCalibration calib = calibration(kWidth, kHeight);
  {
    Recorder recorder(dir, calib);
    const sim::ServedFrames pattern = sim::make_test_pattern_frames(kWidth, kHeight, 6);
    for (std::size_t k = 0; k < pattern.left.size(); ++k) {
      StereoFrame frame;
      frame.seq = k;
      frame.t_left_ns = frame.t_right_ns = static_cast<int64_t>(k) * 33'333'333;
      frame.left = pattern.left[k];
      frame.right = pattern.right[k];
      recorder.write(frame);
    }
  }
  sim::ServedFrames served;
  {
    ReplaySource replay(dir);
    StereoFrame frame;
    while (replay.next(frame)) {
      served.left.push_back(frame.left.clone());
      served.right.push_back(frame.right.clone());
    }
  }
  std::filesystem::remove_all(dir);
  ASSERT_EQ(served.left.size(), 6u);
  sim::FakeRig rig(served, {});
  AravisRigConfig config = rig_config(SyncMode::kTimestamp, "RGB8");
  config.sync.tolerance_ms = 12.0;
  AravisStereo stereo(calib, config);
  const CaptureResult r = capture(stereo, 25, kHangBound, served.left, served.right, 12.0);
  EXPECT_EQ(r.pairs, 25);
  EXPECT_EQ(r.wrong_pixels, 0);
  EXPECT_EQ(r.mixed, 0);
}

// One camera whose image holds left | right: each half comes out as one side.
TEST(AravisStereoLive, SideBySideCameraIsSplitInTwo) {
  const sim::ServedFrames halves = sim::make_test_pattern_frames(kWidth / 2, kHeight, 6);
  sim::ServedFrames wide;
  for (std::size_t k = 0; k < halves.left.size(); ++k) {
    cv::Mat both;
    cv::hconcat(halves.left[k], halves.right[k], both);
    wide.left.push_back(both);
    wide.right.push_back(both);  // the rig's second camera is not used
  }
  sim::FakeRig rig(wide, {});
  AravisRigConfig config;
  config.left.serial = "LEFT01";
  config.left.pixel_format = "RGB8";
  config.sync.mode = SyncMode::kSideBySide;
  AravisStereo stereo(calibration(kWidth / 2, kHeight), config);
  EXPECT_EQ(stereo.camera_count(), 1);
  const CaptureResult r = capture(stereo, 30, kHangBound, halves.left, halves.right, 1000.0);
  EXPECT_EQ(r.pairs, 30);
  EXPECT_EQ(r.wrong_pixels, 0);
  EXPECT_EQ(r.mixed, 0);
}

TEST(AravisStereoLive, PacketLossIsCountedAndIncompleteFramesNeverPassed) {
  sim::FakeRigConfig fake;
  fake.packet_loss = 0.01;
  sim::FakeRig rig(sim::make_test_pattern_frames(160, 120, kServed), fake);
  AravisRigConfig config = rig_config(SyncMode::kTimestamp, "Mono8");
  config.left.resend = ResendPolicy::kNever;
  config.right->resend = ResendPolicy::kNever;
  AravisStereo stereo(calibration(160, 120), config);
  // 14-packet frames at 1 % loss: a quarter of the pairs lose a packet on some side, so 40
  // complete pairs come with a dozen incomplete frames.
  const CaptureResult r = capture(stereo, 40, kHangBound, as_mono8(rig.frames().left),
                                  as_mono8(rig.frames().right), 5.0);
  const CameraHealth left = stereo.health(0);
  const CameraHealth right = stereo.health(1);
  std::printf("pairs %d; %s\n", r.pairs, stereo.stats().detail.c_str());
  EXPECT_EQ(r.pairs, 40);
  EXPECT_EQ(r.wrong_pixels, 0);  // a damaged frame would differ from every served one
  EXPECT_EQ(r.mixed, 0);
  EXPECT_GT(left.stats.incomplete + right.stats.incomplete, 0u);
  EXPECT_GT(left.stats.failed + right.stats.failed, 0u);
  EXPECT_GT(stereo.stats().frames_dropped, 0u);
  EXPECT_TRUE(left.connected && right.connected);
}

// The loss is noticed by the stream going quiet for lost_timeout_ms (the driver's own
// measurement, from its log), not by Aravis' control-channel heartbeat seconds later, and
// never before the timeout. How soon after the kill the report comes is printed, not
// asserted: a loaded machine delays the driver's threads (a 1000 ms budget once failed).
TEST(AravisStereoLive, KilledCameraIsReportedByTheFrameTimeoutAndCaptureResumes) {
  constexpr int kLostTimeoutMs = 500;
  auto log = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(256);
  spdlog::default_logger()->sinks().push_back(log);  // before any driver thread logs
  sim::FakeRig rig(sim::make_test_pattern_frames(kWidth, kHeight, kServed), {});
  AravisRigConfig config = rig_config(SyncMode::kTimestamp, "RGB8");
  config.sync.lost_timeout_ms = kLostTimeoutMs;
  config.sync.reopen_interval_ms = 200;
  auto owned = std::make_unique<AravisStereo>(calibration(kWidth, kHeight), config);
  AravisStereo& stereo = *owned;
  std::atomic<int> pairs{0};
  std::thread consumer([&] {
    StereoFrame frame;
    while (stereo.next(frame)) pairs.fetch_add(1);
  });
  ASSERT_TRUE(stereo.wait_for_connection(1, true, kHangBound));
  EXPECT_TRUE(wait_until([&] { return pairs.load() > 10; }, kHangBound));  // streaming

  rig.stop_camera(1);
  const int64_t killed = monotonic_now_ns();
  const bool reported = stereo.wait_for_connection(1, false, kHangBound);
  const double report_ms = (monotonic_now_ns() - killed) / 1e6;
  RecordProperty("report_ms", static_cast<int>(report_ms));
  std::printf("right camera loss reported after %.0f ms\n", report_ms);
  EXPECT_TRUE(reported);
  int quiet_ms = -1;
  for (const std::string& line : log->last_formatted()) {
    const auto at = line.find("right camera");
    const auto why = line.find("lost (no complete frame for ");
    if (at != std::string::npos && why != std::string::npos) {
      quiet_ms = std::atoi(line.c_str() + why + std::strlen("lost (no complete frame for "));
    }
  }
  std::printf("the driver saw no frame for %d ms\n", quiet_ms);
  EXPECT_GE(quiet_ms, kLostTimeoutMs) << "not reported as the stream timing out";

  // The left camera keeps streaming while the right is away, and nothing pairs with it.
  const uint64_t left_before = stereo.health(0).frames;
  const int pairs_before = pairs.load();
  EXPECT_TRUE(wait_until([&] { return stereo.health(0).frames >= left_before + 20; }, kHangBound));
  EXPECT_TRUE(stereo.health(0).connected);
  EXPECT_LE(pairs.load() - pairs_before, 1);  // nothing can pair with a missing camera

  rig.start_camera(1);
  const int64_t back = monotonic_now_ns();
  EXPECT_TRUE(stereo.wait_for_connection(1, true, kHangBound));
  std::printf("right camera reopened after %.0f ms\n", (monotonic_now_ns() - back) / 1e6);
  const int pairs_back = pairs.load();
  EXPECT_TRUE(wait_until([&] { return pairs.load() >= pairs_back + 25; }, kHangBound));
  const CameraHealth right = stereo.health(1);
  EXPECT_EQ(right.lost, 1u);
  EXPECT_EQ(right.reopens, 1u);
  EXPECT_EQ(stereo.stats().reconnects, 1u);
  stereo.stop();
  consumer.join();
  owned.reset();       // while the cameras still answer its AcquisitionStop
  rig.stop_camera(0);  // no thread logs while the sink is taken out again
  rig.stop_camera(1);
  auto& sinks = spdlog::default_logger()->sinks();
  sinks.erase(std::remove(sinks.begin(), sinks.end(), log), sinks.end());
}

std::string open_error(const AravisRigConfig& config) {
  const int64_t start = monotonic_now_ns();
  std::string msg;
  try {
    AravisStereo stereo(calibration(kWidth, kHeight), config);
  } catch (const CameraError& e) {
    msg = e.what();
  }
  std::printf("%.0f ms: %s\n", (monotonic_now_ns() - start) / 1e6, msg.c_str());
  return msg;
}

TEST(AravisStereoLive, BadInputGivesErrorsNamingTheCamera) {
  sim::FakeRig rig(sim::make_test_pattern_frames(kWidth, kHeight, 2), {});

  AravisRigConfig unknown_serial = rig_config(SyncMode::kTimestamp, "RGB8");
  unknown_serial.left.serial = "NOPE99";
  std::string msg = open_error(unknown_serial);
  EXPECT_NE(msg.find("left camera (serial 'NOPE99')"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not found"), std::string::npos) << msg;
  EXPECT_NE(msg.find("LEFT01"), std::string::npos) << msg;  // lists what it did find

  AravisRigConfig unknown_address = rig_config(SyncMode::kTimestamp, "RGB8");
  unknown_address.right->address = "127.0.0.9";
  msg = open_error(unknown_address);
  EXPECT_NE(msg.find("right camera (address 127.0.0.9)"), std::string::npos) << msg;

  // BGR8 is a format hmc converts but the fake camera does not offer.
  AravisRigConfig not_offered = rig_config(SyncMode::kTimestamp, "BGR8");
  not_offered.left.pixel_format = "RGB8";
  msg = open_error(not_offered);
  EXPECT_NE(msg.find("right camera (serial 'RIGHT01', address 127.0.0.2)"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("does not offer pixel format 'BGR8'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("RGB8"), std::string::npos) << msg;

  // Mono16 is offered by the camera but not converted by hmc: refused before opening.
  AravisRigConfig unsupported = rig_config(SyncMode::kTimestamp, "RGB8");
  unsupported.right->pixel_format = "Mono16";
  msg = open_error(unsupported);
  EXPECT_NE(msg.find("right camera (address 127.0.0.2)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'Mono16' is not supported"), std::string::npos) << msg;

  // One device named twice, by serial and by address: caught although the names differ
  // (the address is compared before opening, the serial after).
  AravisRigConfig twice = rig_config(SyncMode::kTimestamp, "RGB8");
  twice.right->address = "127.0.0.1";
  msg = open_error(twice);
  EXPECT_NE(msg.find("right camera (address 127.0.0.1)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("same device as the left camera"), std::string::npos) << msg;

  // A hardware trigger line the camera does not have.
  AravisRigConfig bad_line = rig_config(SyncMode::kHardwareTrigger, "RGB8");
  bad_line.left.trigger_line = "Line7";
  msg = open_error(bad_line);
  EXPECT_NE(msg.find("left camera (serial 'LEFT01', address 127.0.0.1)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'Line7'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Line0"), std::string::npos) << msg;  // lists the lines it has

  // After all that the rig still opens.
  EXPECT_EQ(open_error(rig_config(SyncMode::kTimestamp, "RGB8")), "");
}

}  // namespace
}  // namespace hmc::drivers

// main() is tests/drivers/netns_main.cc: the tests run inside a private network namespace.
