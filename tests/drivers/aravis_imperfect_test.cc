// AravisStereo against imperfect fake cameras (real GVCP and GVSP over UDP, in a private
// network namespace like aravis_live_test): each camera's clock is offset by seconds, drifts
// by 100 ppm the other way from its partner's and jitters; each skips 5 % of its ticks and
// loses packets. Pairing and clock mapping must hold: every delivered pair is one served tick,
// damaged frames are counted and never delivered, and the mapped timestamps step by whole
// frame periods. Counts, not speed: a loaded machine only makes the capture take longer.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "core/clock.h"
#include "drivers/aravis/aravis_stereo.h"
#include "model/calibration.h"
#include "sim/fake_rig/fake_rig.h"
#include "sim/fake_rig/pair_check.h"

namespace hmc::drivers {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;
// More served frames than ticks in the clock offsets' difference (5 s = 150 ticks is 22 mod
// 64), so a pair of the wrong tick, or a mapping seconds off, cannot look right.
constexpr int kServed = 64;
constexpr double kFps = 30.0;

model::StereoCalibration calibration() {
  model::StereoCalibration c = model::default_stereo_calibration();
  c.left.width = c.right.width = kWidth;
  c.left.height = c.right.height = kHeight;
  return c;
}

AravisRigConfig rig_config() {
  AravisRigConfig rig;
  rig.left.address = "127.0.0.1";
  rig.left.pixel_format = "RGB8";
  rig.left.resend = ResendPolicy::kNever;
  CameraSourceConfig right;
  right.address = "127.0.0.2";
  right.pixel_format = "RGB8";
  right.resend = ResendPolicy::kNever;
  rig.right = right;
  rig.sync.mode = SyncMode::kTimestamp;
  rig.sync.frame_rate_hz = kFps;
  rig.sync.tolerance_ms = 5.0;
  return rig;
}

sim::FakeRigConfig imperfect_rig() {
  sim::FakeRigConfig fake;
  fake.frame_rate_hz = kFps;
  fake.packet_loss = 0.002;  // 42-packet frames: about 8 % of them arrive incomplete
  fake.left_faults.clock_offset_ns = 3'000'000'000;
  fake.left_faults.clock_drift_ppm = 100.0;
  fake.left_faults.timestamp_jitter_ns = 200'000.0;
  fake.left_faults.drop_probability = 0.05;
  fake.right_faults.clock_offset_ns = -2'000'000'000;
  fake.right_faults.clock_drift_ppm = -100.0;
  fake.right_faults.timestamp_jitter_ns = 200'000.0;
  fake.right_faults.drop_probability = 0.05;
  fake.faults_seed = 29;
  return fake;
}

TEST(AravisImperfectRig, OffsetDriftJitterDropsAndLossStillPairTheSameTick) {
  sim::FakeRig rig(sim::make_test_pattern_frames(kWidth, kHeight, kServed), imperfect_rig());
  AravisStereo stereo(calibration(), rig_config());
  sim::PairChecker check(rig);
  constexpr int kPairs = 300;  // 10 s of ticks and more: past the mapper's first drift fit
  // Only a driver that stops delivering reaches this bound; then the counts below fail.
  const int64_t hang_bound = monotonic_now_ns() + 150'000'000'000;
  StereoFrame frame;
  while (check.figures().pairs < kPairs && monotonic_now_ns() < hang_bound && stereo.next(frame)) {
    check.add(frame);
  }
  const sim::PairCheckFigures& f = check.figures();
  const CameraHealth left = stereo.health(0);
  const CameraHealth right = stereo.health(1);
  std::printf(
      "pairs %llu, mismatched %llu, damaged %llu, non-monotonic %llu, bad spacing %llu; mapping "
      "error mean %.1f us, mean |e| %.1f us, max |e| %.1f us; |t_l - t_r| max %.1f us\n"
      "rig dropped %llu + %llu\n%s\n",
      static_cast<unsigned long long>(f.pairs), static_cast<unsigned long long>(f.mismatched),
      static_cast<unsigned long long>(f.damaged), static_cast<unsigned long long>(f.non_monotonic),
      static_cast<unsigned long long>(f.bad_spacing), f.error_mean_us, f.error_mean_abs_us,
      f.error_max_abs_us, f.left_right_max_abs_us,
      static_cast<unsigned long long>(rig.frames_dropped(0)),
      static_cast<unsigned long long>(rig.frames_dropped(1)), stereo.stats().detail.c_str());

  ASSERT_EQ(f.pairs, static_cast<uint64_t>(kPairs));
  EXPECT_EQ(f.mismatched, 0u);
  EXPECT_EQ(f.damaged, 0u);  // an incomplete frame would equal no served frame
  EXPECT_EQ(f.scored, 2u * kPairs);
  EXPECT_EQ(f.non_monotonic, 0u);
  EXPECT_EQ(f.bad_spacing, 0u);
  // Unmapped, the timestamps would be 3 s and 2 s off; a third of a period is far beyond
  // the jitter and the transport latency the mapping leaves.
  EXPECT_LT(f.error_max_abs_us, 1e6 / kFps / 3.0);

  // The rig skipped ticks on both sides: the receiver saw the gaps, and each skipped frame's
  // partner was dropped unpaired, never paired with a neighbouring tick.
  EXPECT_GT(rig.frames_dropped(0), 0u);
  EXPECT_GT(rig.frames_dropped(1), 0u);
  EXPECT_GT(left.stats.missing_frames, 0u);
  EXPECT_GT(right.stats.missing_frames, 0u);
  EXPECT_GT(left.dropped, 0u);
  EXPECT_GT(right.dropped, 0u);
  // Lost packets left incomplete frames, counted and dropped.
  EXPECT_GT(left.stats.incomplete + right.stats.incomplete, 0u);
  EXPECT_GE(stereo.stats().frames_dropped,
            left.stats.incomplete + right.stats.incomplete + left.dropped + right.dropped);
  EXPECT_TRUE(left.connected && right.connected);
}

}  // namespace
}  // namespace hmc::drivers

// main() is tests/drivers/netns_main.cc: the tests run inside a private network namespace.
