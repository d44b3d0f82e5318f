// RecordingSource: what passes through is written in the recording format and replays
// identically through ReplaySource (pixels, seq, timestamps, pan/tilt), even when the consumer
// overwrites its frame buffers right after next() as the tracker's frame ring does.
#include "drivers/recording/recording_source.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "../common/temp_dir.h"
#include "drivers/recording/recorder.h"
#include "drivers/recording/replay_source.h"
#include "model/calibration.h"

namespace hmc::drivers {
namespace {

namespace fs = std::filesystem;

constexpr int kW = 64;
constexpr int kH = 48;

// A fresh directory for the test, removed at its end.
class TempDir : public test_support::TempDir {
 public:
  TempDir() : test_support::TempDir("hmc_recsrc_") {}
};

model::StereoCalibration small_calib() {
  model::StereoCalibration c = model::default_stereo_calibration();
  c.left.width = c.right.width = kW;
  c.left.height = c.right.height = kH;
  return c;
}

// A source recording of `n` random frames with distinct pan/tilt; returns what it holds.
std::vector<StereoFrame> write_source(const fs::path& dir, int n) {
  cv::RNG rng(11);
  std::vector<StereoFrame> frames;
  Recorder rec(dir, small_calib());
  for (int i = 0; i < n; ++i) {
    StereoFrame f;
    f.seq = 5 + 2 * i;
    f.t_left_ns = 2'000'000'000 + i * 33'333'333LL;
    f.t_right_ns = f.t_left_ns + 1234;
    f.pan_rad = 0.01 * i - 0.2;
    f.tilt_rad = -0.005 * i + 0.1;
    f.left.create(kH, kW, CV_8UC3);
    f.right.create(kH, kW, CV_8UC3);
    rng.fill(f.left, cv::RNG::UNIFORM, 0, 256);
    rng.fill(f.right, cv::RNG::UNIFORM, 0, 256);
    rec.write(f);
    frames.push_back(f);
  }
  rec.close();
  return frames;
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

// Pulls every frame through `source`, scribbling over the consumer's buffers after each.
std::vector<uint64_t> drain(StereoSource& source) {
  std::vector<uint64_t> seqs;
  StereoFrame f;
  while (source.next(f)) {
    seqs.push_back(f.seq);
    f.left.setTo(cv::Scalar::all(0));
    f.right.setTo(cv::Scalar::all(255));
  }
  return seqs;
}

TEST(RecordingSource, EveryFrameRoundTripsThroughReplay) {
  TempDir tmp;
  const std::vector<StereoFrame> expected = write_source(tmp.path() / "in", 12);
  RecordingSourceConfig config;
  config.queue_frames = 2;  // smaller than the stream: the source waits for the writer
  config.block_when_full = true;
  {
    RecordingSource rec(std::make_unique<ReplaySource>(tmp.path() / "in"), tmp.path() / "out",
                        config);
    EXPECT_TRUE(rec.calibration().left.K.isApprox(small_calib().left.K));
    EXPECT_EQ(drain(rec).size(), expected.size());
    rec.close();
    const RecordingStats s = rec.recording_stats();
    EXPECT_EQ(s.frames_recorded, expected.size());
    EXPECT_EQ(s.frames_skipped, 0u);
    EXPECT_TRUE(s.error.empty()) << s.error;
    const SourceStats ss = rec.stats();
    EXPECT_EQ(ss.frames_out, expected.size());  // the wrapped source's counters pass through
    EXPECT_NE(ss.detail.find("12 frames written, 0 skipped"), std::string::npos) << ss.detail;
  }
  ReplaySource replay(tmp.path() / "out");
  ASSERT_EQ(replay.frame_count(), expected.size());
  EXPECT_EQ(replay.calibration().left.width, kW);
  EXPECT_TRUE(replay.calibration().T.isApprox(small_calib().T));
  StereoFrame f;
  std::size_t i = 0;
  while (replay.next(f)) {
    ASSERT_LT(i, expected.size());
    const StereoFrame& e = expected[i];
    EXPECT_EQ(f.seq, e.seq);
    EXPECT_EQ(f.t_left_ns, e.t_left_ns);
    EXPECT_EQ(f.t_right_ns, e.t_right_ns);
    EXPECT_NEAR(f.pan_rad, e.pan_rad, 1e-9);
    EXPECT_NEAR(f.tilt_rad, e.tilt_rad, 1e-9);
    EXPECT_TRUE(same_pixels(f.left, e.left)) << "left " << i;
    EXPECT_TRUE(same_pixels(f.right, e.right)) << "right " << i;
    ++i;
  }
  EXPECT_EQ(i, expected.size());
}

TEST(RecordingSource, LiveModeNeverWaitsAndCountsWhatItSkips) {
  TempDir tmp;
  const std::vector<StereoFrame> expected = write_source(tmp.path() / "in", 20);
  RecordingSourceConfig config;
  config.queue_frames = 1;
  config.block_when_full = false;
  config.recorder.png_compression = 9;  // a slow writer
  uint64_t recorded = 0;
  {
    RecordingSource rec(std::make_unique<ReplaySource>(tmp.path() / "in"), tmp.path() / "out",
                        config);
    EXPECT_EQ(drain(rec).size(), expected.size());  // the consumer gets every frame
    rec.close();
    const RecordingStats s = rec.recording_stats();
    EXPECT_EQ(s.frames_recorded + s.frames_skipped, expected.size());
    EXPECT_GE(s.frames_recorded, 1u);
    recorded = s.frames_recorded;
  }
  // What was recorded is a valid recording whose frames are the source's own.
  ReplaySource replay(tmp.path() / "out");
  ASSERT_EQ(replay.frame_count(), recorded);
  StereoFrame f;
  std::size_t j = 0;
  while (replay.next(f)) {
    while (j < expected.size() && expected[j].seq != f.seq) ++j;
    ASSERT_LT(j, expected.size()) << "seq " << f.seq << " was never served";
    EXPECT_TRUE(same_pixels(f.left, expected[j].left)) << f.seq;
    EXPECT_TRUE(same_pixels(f.right, expected[j].right)) << f.seq;
    EXPECT_NEAR(f.pan_rad, expected[j].pan_rad, 1e-9);
  }
}

TEST(RecordingSource, RefusesADirectoryThatHoldsARecording) {
  TempDir tmp;
  write_source(tmp.path() / "in", 2);
  try {
    RecordingSource rec(std::make_unique<ReplaySource>(tmp.path() / "in"), tmp.path() / "in");
    FAIL() << "recorded over an existing recording";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((tmp.path() / "in").string()), std::string::npos)
        << e.what();
  }
}

TEST(RecordingSource, AFrameOfTheWrongSizeIsSkippedNotFatal) {
  TempDir tmp;
  write_source(tmp.path() / "in", 3);
  // The wrapped source claims a calibration that does not match its frames' size.
  class Resized final : public StereoSource {
   public:
    explicit Resized(const fs::path& dir) : inner_(dir) {}
    bool next(StereoFrame& out) override {
      if (!inner_.next(out)) return false;
      if (out.seq == 7) {
        out.left = cv::Mat(kH / 2, kW / 2, CV_8UC3, cv::Scalar::all(1));
        out.right = out.left.clone();
      }
      return true;
    }
    void stop() override { inner_.stop(); }
    SourceStats stats() const override { return inner_.stats(); }
    const model::StereoCalibration& calibration() const override { return inner_.calibration(); }

   private:
    ReplaySource inner_;
  };
  RecordingSourceConfig config;
  config.block_when_full = true;
  RecordingSource rec(std::make_unique<Resized>(tmp.path() / "in"), tmp.path() / "out", config);
  EXPECT_EQ(drain(rec).size(), 3u);
  rec.close();
  EXPECT_EQ(rec.recording_stats().frames_recorded, 2u);
  EXPECT_EQ(rec.recording_stats().frames_skipped, 1u);
  EXPECT_EQ(ReplaySource(tmp.path() / "out").frame_count(), 2u);
}

}  // namespace
}  // namespace hmc::drivers
