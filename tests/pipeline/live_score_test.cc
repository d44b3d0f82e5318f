// Scoring a live run against the served recording's truth (pipeline/eval/live_score.h), on a
// small hand-made recording, served log and pose file whose figures are known.
#include "pipeline/eval/live_score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "../common/temp_dir.h"
#include "drivers/recording/frames_csv.h"
#include "drivers/recording/truth_csv.h"
#include "pipeline/tracker/pose_output.h"

namespace hmc::pipeline {
namespace {

namespace fs = std::filesystem;

class LiveScoreTest : public testing::Test {
 protected:
  void SetUp() override { fs::create_directories(dir_ / "rec"); }

  /// Three recording frames (seq 10, 11, 12) whose joints all sit at (k, 0, 2.5) m.
  void write_recording() {
    std::ofstream frames(dir_ / "rec" / "frames.csv");
    frames << drivers::kFramesCsvHeader << "\n";
    std::vector<drivers::TruthRow> truth;
    for (int k = 0; k < 3; ++k) {
      frames << 10 + k << "," << k * 33'333'333 << "," << k * 33'333'333 << ",0,0,left/" << k
             << ".png,right/" << k << ".png\n";
      drivers::TruthRow row;
      row.seq = static_cast<uint64_t>(10 + k);
      row.joints_W.fill(Eigen::Vector3d(k, 0.0, 2.5));
      truth.push_back(row);
    }
    drivers::write_truth_csv(dir_ / "rec" / "truth.csv", truth);
  }

  /// A pose line at `t_ns` with every joint at `p`.
  static std::string pose_line(int64_t t_ns, const Eigen::Vector3d& p, pf::TrackStatus status) {
    PoseRecord r;
    r.t_device_ns = t_ns;
    r.status = status;
    r.joints.fill(p);
    fmt::memory_buffer out;
    format_pose_json(r, out);
    return fmt::to_string(out);
  }

  test_support::TempDir tmp_{"hmc_live_score_"};
  const fs::path dir_ = tmp_.path();
};

TEST_F(LiveScoreTest, PosesAreScoredAgainstTheFrameServedAtTheirTime) {
  write_recording();
  // The rig served frames 2, 0, 1 (it loops) at 1.0, 1.033, 1.066 s; the right camera's fills
  // are ignored.
  std::ofstream(dir_ / "served.csv") << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,"
                                        "tilt_rad\n"
                                        "1000000000,0,0,2,0,0,0\n"
                                        "1000100000,1,0,2,0,0,0\n"
                                        "1033000000,0,1,0,0,0,0\n"
                                        "1066000000,0,2,1,0,0,0\n";
  std::ofstream poses(dir_ / "poses.jsonl");
  constexpr pf::TrackStatus kTracking = pf::TrackStatus::kTracking;
  constexpr pf::TrackStatus kSearching = pf::TrackStatus::kSearching;
  poses << pose_line(1'002'000'000, {2.0, 0.0, 2.5}, kTracking) << "\n"   // frame 2: exact
        << pose_line(1'031'000'000, {0.1, 0.0, 2.5}, kTracking) << "\n"   // frame 0: 10 cm off
        << pose_line(1'066'000'000, {5.0, 0.0, 2.5}, kSearching) << "\n"  // not scored
        << pose_line(1'200'000'000, {0.0, 0.0, 2.5}, kTracking) << "\n";  // nothing served
  poses.close();
  const LiveScore s = score_live_run(dir_ / "rec", dir_ / "served.csv", dir_ / "poses.jsonl",
                                     model::default_stereo_calibration());
  EXPECT_EQ(s.poses, 4);
  EXPECT_EQ(s.matched, 3);
  EXPECT_EQ(s.tracking, 2);
  EXPECT_EQ(s.rms.frames, 2);
  EXPECT_NEAR(s.rms.mean_rms_m, std::sqrt(0.01 / 2.0), 1e-9);
  // In view: the fills from 1.0 s to the last pose; frame 2's joints at x = 2 m are outside a
  // 60 degree view at 2.5 m, frames 0 and 1 inside.
  EXPECT_EQ(s.fills, 3);
  EXPECT_EQ(s.head_in_view, 2);

  LiveScoreOptions all;
  all.tracking_only = false;
  const LiveScore every = score_live_run(dir_ / "rec", dir_ / "served.csv", dir_ / "poses.jsonl",
                                         model::default_stereo_calibration(), all);
  EXPECT_EQ(every.rms.frames, 3);
}

// A loaded machine fills frames late (here 20 and 25 ms after their ticks, most of a period);
// the device stamps name the ticks, so each pose still meets the frame it was tracked on, not
// the neighbouring one (matched by fill time, the second pose would be scored against frame 0
// and the third would match nothing).
TEST_F(LiveScoreTest, LateFillsAreMatchedByTheirDeviceStamps) {
  write_recording();
  // Device clock 5 s ahead of the host's; ticks at 1.0, 1.033, 1.066 s host time.
  std::ofstream(dir_ / "served.csv") << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,"
                                        "tilt_rad\n"
                                        "1000000000,0,0,0,6000000000,0,0\n"
                                        "1053000000,0,1,1,6033000000,0,0\n"
                                        "1091000000,0,2,2,6066000000,0,0\n";
  std::ofstream poses(dir_ / "poses.jsonl");
  constexpr pf::TrackStatus kTracking = pf::TrackStatus::kTracking;
  poses << pose_line(1'000'500'000, {0.0, 0.0, 2.5}, kTracking) << "\n"   // frame 0
        << pose_line(1'033'500'000, {1.0, 0.0, 2.5}, kTracking) << "\n"   // frame 1
        << pose_line(1'066'500'000, {2.0, 0.0, 2.5}, kTracking) << "\n";  // frame 2
  poses.close();
  const LiveScore s = score_live_run(dir_ / "rec", dir_ / "served.csv", dir_ / "poses.jsonl",
                                     model::default_stereo_calibration());
  EXPECT_EQ(s.matched, 3);
  EXPECT_EQ(s.frames, (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(s.rms.frames, 3);
  EXPECT_NEAR(s.rms.mean_rms_m, 0.0, 1e-12);
}

TEST_F(LiveScoreTest, BadInputNamesTheFileAndLine) {
  write_recording();
  std::ofstream(dir_ / "served.csv") << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,"
                                        "tilt_rad\n1000,0,0,0,0,0,0\n1033,3,1,0,0,0,0\n";
  try {
    read_served_log(dir_ / "served.csv");
    FAIL() << "a camera 3 was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("served.csv:3"), std::string::npos) << e.what();
  }
  std::ofstream(dir_ / "bad-header.csv") << "time,camera\n";
  EXPECT_THROW(read_served_log(dir_ / "bad-header.csv"), std::runtime_error);
  EXPECT_THROW(read_served_log(dir_ / "missing.csv"), std::runtime_error);
  fs::remove(dir_ / "rec" / "truth.csv");
  try {
    score_live_run(dir_ / "rec", dir_ / "bad-header.csv", dir_ / "poses.jsonl",
                   model::default_stereo_calibration());
    FAIL() << "a recording without truth was scored";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truth.csv"), std::string::npos) << e.what();
  }
}

// Times are whatever int64 the files hold: differences near the limits overflowed (undefined;
// in practice they wrapped, so a fill 2^64 ns before a pose matched it, and a run starting
// near INT64_MIN counted no fill in view).
TEST_F(LiveScoreTest, TimesNearTheInt64LimitsDoNotWrap) {
  write_recording();
  constexpr int64_t kMin = std::numeric_limits<int64_t>::min();
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  constexpr pf::TrackStatus kTracking = pf::TrackStatus::kTracking;
  // Hand-made (no increasing device stamps): the fill times are used as they are.
  std::ofstream(dir_ / "served.csv")
      << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n"
      << kMin + 5 << ",0,0,0,0,0,0\n";
  std::ofstream(dir_ / "poses.jsonl") << pose_line(kMax - 5, {0.0, 0.0, 2.5}, kTracking) << "\n";
  const LiveScore far = score_live_run(dir_ / "rec", dir_ / "served.csv", dir_ / "poses.jsonl",
                                       model::default_stereo_calibration());
  EXPECT_EQ(far.matched, 0);
  EXPECT_EQ(far.fills, 0);

  std::ofstream(dir_ / "poses.jsonl") << pose_line(kMin + 1, {0.0, 0.0, 2.5}, kTracking) << "\n";
  const LiveScore low = score_live_run(dir_ / "rec", dir_ / "served.csv", dir_ / "poses.jsonl",
                                       model::default_stereo_calibration());
  EXPECT_EQ(low.matched, 1);
  EXPECT_EQ(low.fills, 1);
  EXPECT_EQ(low.head_in_view, 1);

  std::ofstream(dir_ / "served.csv")
      << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n"
      << kMax - 5 << ",0,0,0,0,0,0\n";
  std::ofstream(dir_ / "poses.jsonl") << pose_line(kMax - 1, {0.0, 0.0, 2.5}, kTracking) << "\n";
  const LiveScore high = score_live_run(dir_ / "rec", dir_ / "served.csv", dir_ / "poses.jsonl",
                                        model::default_stereo_calibration());
  EXPECT_EQ(high.matched, 1);
  EXPECT_EQ(high.fills, 1);

  // Device stamps that increase but lie 2^63 ns or more from their fill times: no clock offset
  // fits in an int64, so the log is refused, named.
  std::ofstream(dir_ / "served.csv")
      << "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n"
      << kMin + 5 << ",0,0,0," << kMax - 10 << ",0,0\n"
      << kMin + 6 << ",0,1,1," << kMax - 9 << ",0,0\n";
  try {
    score_live_run(dir_ / "rec", dir_ / "served.csv", dir_ / "poses.jsonl",
                   model::default_stereo_calibration());
    FAIL() << "device stamps 2^64 ns from the fill times were accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("served.csv"), std::string::npos) << e.what();
  }
}

TEST(LiveScore, InViewFollowsTheHeadAngles) {
  model::StereoCalibration c = model::default_stereo_calibration();
  const Eigen::Vector3d ahead(0.0, 0.0, 3.0), aside(2.5, 0.0, 3.0);
  EXPECT_TRUE(in_left_view(c, ahead, 0.0, 0.0));
  EXPECT_FALSE(in_left_view(c, aside, 0.0, 0.0));  // 40 degrees off a 60 degree view
  EXPECT_FALSE(in_left_view(c, Eigen::Vector3d(0.0, 0.0, -3.0), 0.0, 0.0));
  // Without a mount W is the camera: the angles change nothing.
  EXPECT_FALSE(in_left_view(c, aside, 0.7, 0.0));
  c.ptu = model::PtuMount{};
  EXPECT_TRUE(in_left_view(c, aside, 0.7, 0.0));  // panned towards it (Ry: +x at positive pan)
  EXPECT_FALSE(in_left_view(c, ahead, 0.7, 0.0));
}

}  // namespace
}  // namespace hmc::pipeline
