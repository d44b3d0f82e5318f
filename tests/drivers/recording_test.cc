#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "../common/temp_dir.h"
#include "core/clock.h"
#include "drivers/recording/recorder.h"
#include "drivers/recording/replay_source.h"
#include "drivers/recording/truth_csv.h"
#include "model/calibration.h"

namespace hmc::drivers {
namespace {

namespace fs = std::filesystem;

constexpr int kW = 64;
constexpr int kH = 48;

// A fresh directory for the test, removed at its end.
class TempDir : public test_support::TempDir {
 public:
  TempDir() : test_support::TempDir("hmc_rec_") {}
};

model::StereoCalibration small_calib() {
  model::StereoCalibration c = model::default_stereo_calibration();
  c.left.width = c.right.width = kW;
  c.left.height = c.right.height = kH;
  return c;
}

struct Expected {
  std::vector<StereoFrame> frames;
  std::vector<TruthRow> truth;
};

StereoFrame random_frame(cv::RNG& rng, uint64_t seq, int64_t t_ns, int type = CV_8UC3) {
  StereoFrame f;
  f.seq = seq;
  f.t_left_ns = t_ns;
  f.t_right_ns = t_ns + rng.uniform(-500000, 500000);
  f.pan_rad = rng.uniform(-1.0, 1.0);
  f.tilt_rad = rng.uniform(-0.5, 0.5);
  f.left.create(kH, kW, type);
  f.right.create(kH, kW, type);
  rng.fill(f.left, cv::RNG::UNIFORM, 0, 256);
  rng.fill(f.right, cv::RNG::UNIFORM, 0, 256);
  return f;
}

// Writes `n` frames with seq 10, 13, 16, ... every `period_ns`, with truth and meta.
Expected write_recording(const fs::path& dir, int n, int64_t period_ns = 33'333'333,
                         int type = CV_8UC3, uint64_t seed = 7,
                         const RecorderConfig& recorder_config = {}) {
  cv::RNG rng(seed);
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> coord(-2.0, 2.0);
  Expected e;
  Recorder rec(dir, small_calib(), recorder_config);
  for (int i = 0; i < n; ++i) {
    StereoFrame f = random_frame(rng, 10 + 3 * i, 1'000'000'000 + i * period_ns, type);
    rec.write(f);
    TruthRow t;
    t.seq = f.seq;
    for (auto& j : t.joints_W) j = Eigen::Vector3d(coord(gen), coord(gen), coord(gen));
    rec.write_truth(t.seq, t.joints_W);
    e.frames.push_back(f);
    e.truth.push_back(t);
  }
  rec.write_meta({{"generator", "recording_test"}, {"seed", std::to_string(seed)}});
  rec.close();
  return e;
}

std::string error_of(const fs::path& dir, const ReplayConfig& config = {}) {
  try {
    ReplaySource src(dir, config);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

void rewrite_line(const fs::path& file, int line_index, const std::string& text) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  in.close();
  ASSERT_LT(line_index, static_cast<int>(lines.size()));
  lines[line_index] = text;
  std::ofstream out(file, std::ios::trunc);
  for (const auto& l : lines) out << l << '\n';
}

TEST(Recording, RoundTripPixelsTimestampsPanTiltTruthMeta) {
  TempDir tmp;
  const Expected e = write_recording(tmp.path(), 6);
  ReplaySource src(tmp.path());
  EXPECT_EQ(src.frame_count(), 6u);
  ASSERT_TRUE(src.has_truth());
  EXPECT_EQ(src.meta().at("generator"), "recording_test");
  EXPECT_EQ(src.calibration().left.width, kW);
  EXPECT_TRUE(src.calibration().left.K.isApprox(small_calib().left.K));
  EXPECT_TRUE(src.calibration().T.isApprox(small_calib().T));
  StereoFrame f;
  std::size_t i = 0;
  while (src.next(f)) {
    ASSERT_LT(i, e.frames.size());
    const StereoFrame& w = e.frames[i];
    EXPECT_EQ(f.seq, w.seq);
    EXPECT_EQ(f.t_left_ns, w.t_left_ns);
    EXPECT_EQ(f.t_right_ns, w.t_right_ns);
    EXPECT_EQ(f.pan_rad, w.pan_rad);  // exact: written with shortest round-trip digits
    EXPECT_EQ(f.tilt_rad, w.tilt_rad);
    EXPECT_TRUE(same_pixels(f.left, w.left)) << "frame " << i;
    EXPECT_TRUE(same_pixels(f.right, w.right)) << "frame " << i;
    EXPECT_GT(f.t_capture_ns, 0);
    ++i;
  }
  EXPECT_EQ(i, e.frames.size());
  ASSERT_EQ(src.truth().size(), e.truth.size());
  for (std::size_t k = 0; k < e.truth.size(); ++k) {
    EXPECT_EQ(src.truth()[k].seq, e.truth[k].seq);
    for (int j = 0; j < model::kJointCount; ++j) {
      EXPECT_EQ(src.truth()[k].joints_W[j], e.truth[k].joints_W[j]) << k << " " << j;
    }
  }
  EXPECT_EQ(find_truth(src.truth(), e.truth[3].seq), 3);
  EXPECT_EQ(find_truth(src.truth(), 11), -1);
  const SourceStats s = src.stats();
  EXPECT_EQ(s.frames_out, 6u);
  EXPECT_EQ(s.frames_damaged, 0u);
}

TEST(TruthCsv, WriterRoundTripsExactlyIncludingUnknownJoints) {
  TempDir tmp;
  std::vector<TruthRow> rows(3);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    rows[i].seq = 5 + 2 * i;
    for (int j = 0; j < model::kJointCount; ++j) {
      rows[i].joints_W[j] = Eigen::Vector3d(0.1 * j + 1.0 / 3.0, -1.25e-7 * i, 2.5 + i);
    }
  }
  rows[1].joints_W[model::kWristR] = Eigen::Vector3d::Constant(std::nan(""));
  const fs::path file = tmp.path() / "truth.csv";
  write_truth_csv(file, rows);
  const std::vector<TruthRow> back = read_truth_csv(file);
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].seq, rows[i].seq);
    for (int j = 0; j < model::kJointCount; ++j) {
      if (i == 1 && j == model::kWristR) {
        EXPECT_TRUE(back[i].joints_W[j].array().isNaN().all());
      } else {
        EXPECT_EQ(back[i].joints_W[j], rows[i].joints_W[j]) << i << " " << j;
      }
    }
  }
  EXPECT_EQ(find_truth(back, 7), 1);
  EXPECT_EQ(find_truth(back, 6), -1);
  std::swap(rows[0], rows[2]);
  EXPECT_THROW(write_truth_csv(file, rows), std::invalid_argument);
}

TEST(Recording, FramesCsvNamesImagesRelativeToTheDirectory) {
  TempDir tmp;
  write_recording(tmp.path(), 2);
  const auto rows = read_frames_csv(tmp.path() / "frames.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].left, "left/000010.png");
  EXPECT_EQ(rows[0].right, "right/000010.png");
  EXPECT_TRUE(fs::exists(tmp.path() / rows[1].left));
  std::ifstream in(tmp.path() / "truth.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("seq,head_x,head_y,head_z,shoulder_l_x", 0), 0u) << header;
  EXPECT_NE(header.find("torso_z"), std::string::npos);
}

TEST(Recording, GreyImagesStayGreyAndBuffersAreReused) {
  TempDir tmp;
  const Expected e = write_recording(tmp.path(), 3, 33'333'333, CV_8UC1);
  ReplayConfig in_next;
  in_next.decode_threads = 0;
  ReplaySource src(tmp.path(), in_next);
  EXPECT_FALSE(src.meta().empty());
  StereoFrame f;
  ASSERT_TRUE(src.next(f));
  EXPECT_EQ(f.left.type(), CV_8UC1);
  EXPECT_TRUE(same_pixels(f.left, e.frames[0].left));
  const uchar* left_data = f.left.data;
  const uchar* right_data = f.right.data;
  ASSERT_TRUE(src.next(f));
  EXPECT_EQ(f.left.data, left_data);
  EXPECT_EQ(f.right.data, right_data);
  EXPECT_TRUE(same_pixels(f.right, e.frames[1].right));
  ReplayConfig unchecked;
  unchecked.check_images = false;
  ReplaySource fast(tmp.path(), unchecked);
  ASSERT_TRUE(fast.next(f));
  EXPECT_TRUE(same_pixels(f.left, e.frames[0].left));
}

TEST(Recording, StartFrameMaxFramesAndLoopKeepSeqIncreasing) {
  TempDir tmp;
  const Expected e = write_recording(tmp.path(), 3);
  {
    ReplayConfig c;
    c.start_frame = 1;
    c.max_frames = 1;
    ReplaySource src(tmp.path(), c);
    StereoFrame f;
    ASSERT_TRUE(src.next(f));
    EXPECT_EQ(f.seq, e.frames[1].seq);
    EXPECT_FALSE(src.next(f));
  }
  ReplayConfig c;
  c.loop = true;
  c.max_frames = 7;
  ReplaySource src(tmp.path(), c);
  StereoFrame f;
  std::vector<uint64_t> seqs;
  std::vector<int64_t> times;
  while (src.next(f)) {
    EXPECT_TRUE(same_pixels(f.left, e.frames[seqs.size() % 3].left)) << seqs.size();
    seqs.push_back(f.seq);
    times.push_back(f.t_left_ns);
  }
  ASSERT_EQ(seqs.size(), 7u);
  for (std::size_t i = 1; i < seqs.size(); ++i) {
    EXPECT_GT(seqs[i], seqs[i - 1]);
    EXPECT_GT(times[i], times[i - 1]);
  }
}

TEST(Recording, MissingDirectoryAndRigYaml) {
  TempDir tmp;
  EXPECT_NE(error_of(tmp.path() / "nope").find("not a directory"), std::string::npos);
  write_recording(tmp.path(), 2);
  fs::remove(tmp.path() / "rig.yaml");
  const std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("rig.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find(tmp.path().string()), std::string::npos) << e;
}

TEST(Recording, MissingFramesCsv) {
  TempDir tmp;
  write_recording(tmp.path(), 2);
  fs::remove(tmp.path() / "frames.csv");
  EXPECT_NE(error_of(tmp.path()).find("no frames.csv"), std::string::npos);
}

TEST(Recording, MalformedFramesRowNamesItsLine) {
  TempDir tmp;
  write_recording(tmp.path(), 4);
  rewrite_line(tmp.path() / "frames.csv", 2,
               "13,1033333333,abc,0,0,left/000013.png,right/000013.png");
  std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("frames.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("t_right_ns"), std::string::npos) << e;
  rewrite_line(tmp.path() / "frames.csv", 2, "13,1033333333,1033333333,0,0");
  e = error_of(tmp.path());
  EXPECT_NE(e.find("frames.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("expected 7"), std::string::npos) << e;
  rewrite_line(tmp.path() / "frames.csv", 0, "seq,t_ns,left,right");
  e = error_of(tmp.path());
  EXPECT_NE(e.find("frames.csv:1"), std::string::npos) << e;
  EXPECT_NE(e.find("header"), std::string::npos) << e;
}

TEST(Recording, NonIncreasingSeqNamesItsLine) {
  TempDir tmp;
  write_recording(tmp.path(), 4);
  // Row 3 (line 4) gets the seq of row 2.
  rewrite_line(tmp.path() / "frames.csv", 3,
               "13,1066666666,1066666666,0,0,left/000016.png,right/000016.png");
  const std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("frames.csv:4"), std::string::npos) << e;
  EXPECT_NE(e.find("does not increase"), std::string::npos) << e;
}

TEST(Recording, MalformedTruthRowNamesItsLine) {
  TempDir tmp;
  write_recording(tmp.path(), 3);
  std::string row = "13";
  for (int i = 0; i < 3 * model::kJointCount; ++i) row += i == 5 ? ",x1" : ",0.5";
  rewrite_line(tmp.path() / "truth.csv", 2, row);
  const std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("truth.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("shoulder_l_z"), std::string::npos) << e;
  EXPECT_THROW(read_truth_csv(tmp.path() / "truth.csv"), std::runtime_error);
}

TEST(Recording, MissingImageIsNamedByPath) {
  TempDir tmp;
  write_recording(tmp.path(), 4);
  fs::remove(tmp.path() / "right" / "000016.png");
  const std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("right/000016.png"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
}

TEST(Recording, SizeMismatchBetweenCamerasIsNamed) {
  TempDir tmp;
  write_recording(tmp.path(), 3);
  // Replace one right image with a smaller one and the rig with sizes that do not check it.
  cv::Mat small(kH / 2, kW / 2, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", small, png));
  std::ofstream(tmp.path() / "right" / "000013.png", std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("right/000013.png"), std::string::npos) << e;
  EXPECT_NE(e.find("32x24"), std::string::npos) << e;
  // With the check off, the bad frame is skipped at decode time instead.
  ReplayConfig c;
  c.check_images = false;
  ReplaySource src(tmp.path(), c);
  StereoFrame f;
  int n = 0;
  while (src.next(f)) ++n;
  EXPECT_EQ(n, 2);
  EXPECT_EQ(src.stats().frames_damaged, 1u);
}

// Flips bytes in the middle of a file: the PNG keeps its header and IEND trailer, so only
// decoding finds the damage (CRC / zlib errors).
void corrupt_middle(const fs::path& file) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  const auto size = static_cast<std::streamoff>(fs::file_size(file));
  for (std::streamoff at = size / 2; at < size / 2 + 16; ++at) {
    f.seekg(at);
    const char c = static_cast<char>(f.get() ^ 0x5a);
    f.seekp(at);
    f.put(c);
  }
}

// Replays `dir`, checks that every frame it gives is one of `e`'s with both images intact, and
// returns their seqs; `damaged` gets the source's damaged-frame count.
std::vector<uint64_t> replay_intact_seqs(const fs::path& dir, const ReplayConfig& config,
                                         const Expected& e, uint64_t& damaged) {
  ReplaySource src(dir, config);
  StereoFrame f;
  std::vector<uint64_t> seqs;
  while (src.next(f)) {
    const auto it = std::find_if(e.frames.begin(), e.frames.end(),
                                 [&](const StereoFrame& w) { return w.seq == f.seq; });
    EXPECT_NE(it, e.frames.end()) << f.seq;
    if (it == e.frames.end()) break;
    EXPECT_TRUE(same_pixels(f.left, it->left)) << f.seq;
    EXPECT_TRUE(same_pixels(f.right, it->right)) << f.seq;
    seqs.push_back(f.seq);
  }
  damaged = src.stats().frames_damaged;
  EXPECT_EQ(src.stats().frames_out, seqs.size());
  return seqs;
}

TEST(Recording, CorruptImageMidStreamIsReportedAndSkipped) {
  TempDir tmp;
  const Expected e = write_recording(tmp.path(), 4);
  corrupt_middle(tmp.path() / "right" / "000016.png");
  // It opens: the damage is not visible without decoding.
  uint64_t damaged = 0;
  EXPECT_EQ(replay_intact_seqs(tmp.path(), {}, e, damaged), (std::vector<uint64_t>{10, 13, 19}));
  EXPECT_EQ(damaged, 1u);
}

TEST(Recording, TruncatedImageMidSequenceIsSkippedWhenAllowed) {
  TempDir tmp;
  const Expected e = write_recording(tmp.path(), 5);
  const fs::path victim = tmp.path() / "left" / "000016.png";
  fs::resize_file(victim, fs::file_size(victim) / 2);
  // Garbage in place of another image: no valid PNG header at all.
  std::ofstream(tmp.path() / "right" / "000022.png", std::ios::trunc) << "not a png";
  ReplayConfig c;
  c.fail_on_damaged = false;
  uint64_t damaged = 0;
  EXPECT_EQ(replay_intact_seqs(tmp.path(), c, e, damaged), (std::vector<uint64_t>{10, 13, 19}));
  EXPECT_EQ(damaged, 2u);
}

TEST(Recording, TruncatedImageFailsAtOpenNamingThePath) {
  TempDir tmp;
  write_recording(tmp.path(), 3);
  const fs::path victim = tmp.path() / "right" / "000013.png";
  fs::resize_file(victim, fs::file_size(victim) - 5);
  std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("right/000013.png"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  EXPECT_NE(e.find("seq 13"), std::string::npos) << e;
  std::ofstream(victim, std::ios::trunc) << "not a png";
  e = error_of(tmp.path());
  EXPECT_NE(e.find("right/000013.png"), std::string::npos) << e;
  EXPECT_NE(e.find("no valid PNG header"), std::string::npos) << e;
}

// The recording formats are PNG and raw.zst: a frames.csv row naming any other file (here a
// JPEG that OpenCV would decode) fails at open naming it, or is skipped and counted when allowed.
TEST(Recording, ImageOfNeitherRecordingFormatFailsAtOpenOrIsSkipped) {
  TempDir tmp;
  const Expected e = write_recording(tmp.path(), 3);
  const cv::Mat left13 = cv::imread((tmp.path() / "left" / "000013.png").string());
  ASSERT_TRUE(cv::imwrite((tmp.path() / "left" / "000013.jpg").string(), left13));
  std::string frames;
  {
    std::ifstream in(tmp.path() / "frames.csv");
    frames.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::size_t at = frames.find("left/000013.png");
  ASSERT_NE(at, std::string::npos);
  frames.replace(at, 15, "left/000013.jpg");
  std::ofstream(tmp.path() / "frames.csv", std::ios::trunc) << frames;
  const std::string err = error_of(tmp.path());
  EXPECT_NE(err.find("left/000013.jpg is neither a PNG (.png) nor a raw.zst image"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("seq 13"), std::string::npos) << err;
  ReplayConfig c;
  c.fail_on_damaged = false;
  ReplaySource src(tmp.path(), c);
  StereoFrame f;
  std::vector<uint64_t> seqs;
  while (src.next(f)) seqs.push_back(f.seq);
  EXPECT_EQ(seqs, (std::vector<uint64_t>{10, 16}));
  EXPECT_EQ(src.stats().frames_damaged, 1u);
}

TEST(Recording, LeftRightSizeMismatchIsNamed) {
  TempDir tmp;
  write_recording(tmp.path(), 2);
  // A rig whose right camera is smaller, and right images of that size: each camera agrees
  // with rig.yaml but the pair does not.
  model::StereoCalibration calib = small_calib();
  calib.right.width = kW / 2;
  calib.right.height = kH / 2;
  model::save_stereo_calibration(calib, tmp.path() / "rig.yaml");
  const cv::Mat small(kH / 2, kW / 2, CV_8UC3, cv::Scalar(1, 2, 3));
  for (const char* name : {"000010.png", "000013.png"}) {
    ASSERT_TRUE(cv::imwrite((tmp.path() / "right" / name).string(), small));
  }
  const std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("size mismatch between cameras"), std::string::npos) << e;
  EXPECT_NE(e.find("left/000010.png is 64x48"), std::string::npos) << e;
  EXPECT_NE(e.find("right/000010.png is 32x24"), std::string::npos) << e;
}

TEST(Recording, RealtimePacingFollowsTimestamps) {
  TempDir tmp;
  constexpr int64_t kPeriod = 20'000'000;  // 20 ms
  write_recording(tmp.path(), 5, kPeriod);
  for (const double speed : {1.0, 2.0}) {
    ReplayConfig c;
    c.realtime = true;
    c.speed = speed;
    ReplaySource src(tmp.path(), c);
    StereoFrame f;
    std::vector<int64_t> capture, recorded;
    while (src.next(f)) {
      capture.push_back(f.t_capture_ns);
      recorded.push_back(f.t_left_ns);
    }
    ASSERT_EQ(capture.size(), 5u);
    for (std::size_t i = 1; i < capture.size(); ++i) {
      EXPECT_GE(capture[i], capture[i - 1]);
      // Never released before its recorded time (scaled by speed) since the first frame, which
      // anchors the clocks (1 ns slack for the rounding of the scaled offset).
      const double due = static_cast<double>(recorded[i] - recorded[0]) / speed;
      EXPECT_GE(static_cast<double>(capture[i] - capture[0]), due - 1.0) << i << " x" << speed;
    }
  }
}

TEST(Recording, StopInterruptsARealtimeWait) {
  TempDir tmp;
  // The second frame is due after 4 s (a longer gap is not waited through: see below).
  write_recording(tmp.path(), 2, 4'000'000'000);
  ReplayConfig c;
  c.realtime = true;
  ReplaySource src(tmp.path(), c);
  StereoFrame f;
  ASSERT_TRUE(src.next(f));
  std::atomic<bool> returned{false};
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    src.stop();
  });
  const int64_t t0 = monotonic_now_ns();
  const bool got = src.next(f);
  const int64_t waited = monotonic_now_ns() - t0;
  stopper.join();
  EXPECT_FALSE(got);
  EXPECT_LT(waited, 3'000'000'000);  // returned long before the frame was due
  EXPECT_FALSE(src.next(f));         // stays stopped
  EXPECT_EQ(src.stats().frames_out, 1u);
}

// A recorded clock that jumps (here by 1e15 ns, 11.6 days) is not waited through: the frame
// after the jump comes at once, and the pacing starts again from it.
TEST(Recording, RealtimeReplayDoesNotWaitThroughAClockJump) {
  TempDir tmp;
  write_recording(tmp.path(), 4, 20'000'000);
  const fs::path frames = tmp.path() / "frames.csv";
  std::ifstream in(frames);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  in.close();
  std::ofstream out(frames, std::ios::trunc);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i < 3) {
      out << lines[i] << "\n";
      continue;
    }
    // Rows 3 and on: t_left_ns and t_right_ns 1e15 ns later.
    std::vector<std::string> f;
    std::stringstream row(lines[i]);
    for (std::string field; std::getline(row, field, ',');) f.push_back(field);
    ASSERT_EQ(f.size(), 7u);
    for (int k : {1, 2}) f[k] = std::to_string(std::stoll(f[k]) + 1'000'000'000'000'000);
    out << f[0];
    for (std::size_t k = 1; k < f.size(); ++k) out << "," << f[k];
    out << "\n";
  }
  out.close();
  ReplayConfig c;
  c.realtime = true;
  ReplaySource src(tmp.path(), c);
  StereoFrame f;
  const int64_t t0 = monotonic_now_ns();
  int n = 0;
  while (src.next(f)) ++n;
  EXPECT_EQ(n, 4);
  EXPECT_LT(monotonic_now_ns() - t0, 5'000'000'000);
}

// frames.csv values that parse but cannot be right are named by line: a pan of 1e300 rad, a
// right image 5 s after its left one.
TEST(Recording, ImpossibleAnglesAndUnpairedTimestampsAreNamed) {
  TempDir tmp;
  write_recording(tmp.path(), 3);
  rewrite_line(tmp.path() / "frames.csv", 2,
               "13,1033333333,1033333333,1e300,0,left/000013.png,right/000013.png");
  std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("frames.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("pan_rad"), std::string::npos) << e;
  rewrite_line(tmp.path() / "frames.csv", 2,
               "13,1033333333,6033333333,0,0,left/000013.png,right/000013.png");
  e = error_of(tmp.path());
  EXPECT_NE(e.find("frames.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("not a stereo pair"), std::string::npos) << e;
}

// A spreadsheet program saves CSV with a UTF-8 byte-order mark; the header then printed the
// same as the expected one and still did not match.
TEST(Recording, ByteOrderMarkBeforeTheHeaderIsAccepted) {
  TempDir tmp;
  write_recording(tmp.path(), 3);
  for (const char* name : {"frames.csv", "truth.csv"}) {
    const fs::path file = tmp.path() / name;
    std::ifstream in(file);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    in.close();
    std::ofstream(file, std::ios::trunc) << "\xEF\xBB\xBF" << text;
  }
  ReplaySource src(tmp.path());
  EXPECT_EQ(src.frame_count(), 3u);
  EXPECT_EQ(src.truth().size(), 3u);
}

// A coordinate of 1e300 m printed inf (or null) in the RMS table; NaN still means unknown.
TEST(Recording, TruthCoordinateFarOutOfTheRoomIsNamed) {
  TempDir tmp;
  write_recording(tmp.path(), 3);
  std::string row = "13";
  for (int i = 0; i < 3 * model::kJointCount; ++i) row += i == 4 ? ",1e300" : ",nan";
  rewrite_line(tmp.path() / "truth.csv", 2, row);
  const std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("truth.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("shoulder_l_y"), std::string::npos) << e;
  EXPECT_NE(e.find("1 km"), std::string::npos) << e;
}

// The recording's files, named as directories, are named as such (not "empty file").
TEST(Recording, FramesCsvThatIsADirectoryIsNamed) {
  TempDir tmp;
  write_recording(tmp.path(), 3);
  fs::remove(tmp.path() / "frames.csv");
  fs::create_directory(tmp.path() / "frames.csv");
  const std::string e = error_of(tmp.path());
  EXPECT_NE(e.find("frames.csv: frames.csv is a directory"), std::string::npos) << e;
}

TEST(Recording, StopBeforeNextEndsTheStream) {
  TempDir tmp;
  write_recording(tmp.path(), 2);
  ReplaySource src(tmp.path());
  src.stop();
  StereoFrame f;
  EXPECT_FALSE(src.next(f));
}

// What a replay delivered: per frame seq, timestamps, pan and a checksum of both images.
struct Played {
  std::vector<std::string> frames;
  uint64_t damaged = 0;
  std::size_t distinct_left_buffers = 0;
};

Played play(const fs::path& dir, ReplayConfig c) {
  ReplaySource src(dir, c);
  Played p;
  StereoFrame f;
  std::vector<const uchar*> buffers;
  while (src.next(f)) {
    std::ostringstream line;
    line << f.seq << ' ' << f.t_left_ns << ' ' << f.t_right_ns << ' ' << f.pan_rad << ' '
         << cv::sum(f.left)[0] << ' ' << cv::sum(f.right)[1] << ' ' << f.left.type();
    p.frames.push_back(line.str());
    if (std::find(buffers.begin(), buffers.end(), f.left.data) == buffers.end()) {
      buffers.push_back(f.left.data);
    }
  }
  p.damaged = src.stats().frames_damaged;
  EXPECT_EQ(src.stats().frames_out, p.frames.size());
  p.distinct_left_buffers = buffers.size();
  return p;
}

TEST(Recording, DecodingAheadGivesTheSameFramesForAnyThreadCount) {
  TempDir tmp;
  write_recording(tmp.path(), 9);
  corrupt_middle(tmp.path() / "right" / "000016.png");
  const fs::path truncated = tmp.path() / "left" / "000028.png";
  fs::resize_file(truncated, fs::file_size(truncated) / 2);
  ReplayConfig c;
  c.fail_on_damaged = false;
  c.loop = true;
  c.start_frame = 1;
  c.max_frames = 20;
  c.decode_threads = 0;
  const Played reference = play(tmp.path(), c);
  ASSERT_EQ(reference.frames.size(), 20u);
  // 6 good frames a pass of 8: 20 frames take three passes and three frames of a fourth, which
  // meet 2 + 2 + 2 + 1 damaged ones.
  EXPECT_EQ(reference.damaged, 7u);
  EXPECT_EQ(reference.distinct_left_buffers, 1u);
  for (const auto& [threads, ahead] : {std::pair{1, 1}, {1, 4}, {2, 4}, {3, 2}, {2, 16}}) {
    c.decode_threads = threads;
    c.decode_ahead = ahead;
    const Played p = play(tmp.path(), c);
    EXPECT_EQ(p.frames, reference.frames) << threads << " threads, " << ahead << " ahead";
    EXPECT_EQ(p.damaged, reference.damaged) << threads << " threads, " << ahead << " ahead";
    // Buffers cycle between the ring and the caller's frame: none is allocated per frame.
    EXPECT_LE(p.distinct_left_buffers, static_cast<std::size_t>(ahead) + 1);
  }
}

TEST(Recording, AReplayStoppedOrDroppedWithFramesDecodedAheadEnds) {
  TempDir tmp;
  write_recording(tmp.path(), 6);
  ReplayConfig c;
  c.decode_threads = 2;
  c.decode_ahead = 2;
  c.loop = true;
  {
    ReplaySource src(tmp.path(), c);
    StereoFrame f;
    ASSERT_TRUE(src.next(f));
    src.stop();
    EXPECT_FALSE(src.next(f));
  }  // the decode threads, waiting for a free slot, are joined here
  ReplaySource src(tmp.path(), c);
  StereoFrame f;
  ASSERT_TRUE(src.next(f));
  std::thread stopper([&] { src.stop(); });
  while (src.next(f)) {
  }
  stopper.join();
  EXPECT_GE(src.stats().frames_out, 1u);
}

TEST(Recording, RawZstdImagesRoundTripAndADamagedOneIsSkipped) {
  RecorderConfig zstd;
  zstd.image_format = "raw.zst";
  for (const int type : {CV_8UC3, CV_8UC1}) {
    TempDir tmp;
    const Expected e = write_recording(tmp.path(), 5, 33'333'333, type, 7, zstd);
    ASSERT_TRUE(fs::is_regular_file(tmp.path() / "left" / "000016.raw.zst"));
    EXPECT_FALSE(fs::exists(tmp.path() / "left" / "000016.png"));
    // Damage two frames: a flipped byte (the checksum fails) and a cut file.
    const fs::path flipped = tmp.path() / "right" / "000016.raw.zst";
    {
      std::fstream f(flipped, std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(static_cast<std::streamoff>(fs::file_size(flipped) / 2));
      f.put('\x5a');
    }
    const fs::path cut = tmp.path() / "left" / "000022.raw.zst";
    fs::resize_file(cut, fs::file_size(cut) - 3);
    for (const int threads : {0, 2}) {
      ReplayConfig c;
      c.decode_threads = threads;
      uint64_t damaged = 0;
      EXPECT_EQ(replay_intact_seqs(tmp.path(), c, e, damaged), (std::vector<uint64_t>{10, 13, 19}))
          << threads << " threads";
      EXPECT_EQ(damaged, 2u);
    }
  }
}

TEST(Recording, RawZstdFileWithoutAHeaderFailsAtOpenNamingThePath) {
  TempDir tmp;
  RecorderConfig zstd;
  zstd.image_format = "raw.zst";
  write_recording(tmp.path(), 3, 33'333'333, CV_8UC3, 7, zstd);
  std::ofstream(tmp.path() / "left" / "000013.raw.zst", std::ios::trunc) << "not zstd";
  const std::string error = error_of(tmp.path());
  EXPECT_NE(error.find("000013.raw.zst"), std::string::npos) << error;
  EXPECT_NE(error.find("raw.zst header"), std::string::npos) << error;
}

TEST(Recorder, UnknownImageFormatIsNamed) {
  TempDir tmp;
  RecorderConfig c;
  c.image_format = "jpeg";
  try {
    Recorder rec(tmp.path(), small_calib(), c);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("image_format"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("raw.zst"), std::string::npos) << e.what();
  }
}

TEST(Recorder, RefusesToOverwriteARecording) {
  TempDir tmp;
  write_recording(tmp.path(), 1);
  try {
    Recorder again(tmp.path(), small_calib());
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("already holds a recording"), std::string::npos);
  }
}

TEST(Recorder, RejectsBadFrames) {
  TempDir tmp;
  cv::RNG rng(3);
  Recorder rec(tmp.path() / "r", small_calib());
  StereoFrame f = random_frame(rng, 5, 100);
  rec.write(f);
  EXPECT_THROW(rec.write(f), std::invalid_argument);  // same seq again
  StereoFrame g = random_frame(rng, 6, 200);
  g.right = cv::Mat(kH, kW + 2, CV_8UC3, cv::Scalar::all(0));
  try {
    rec.write(g);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rig.yaml says 64x48"), std::string::npos) << e.what();
  }
  EXPECT_EQ(rec.frames_written(), 1u);
  rec.close();
  EXPECT_THROW(rec.write(random_frame(rng, 9, 300)), std::logic_error);
  ReplaySource src(tmp.path() / "r");
  EXPECT_EQ(src.frame_count(), 1u);
}

}  // namespace
}  // namespace hmc::drivers
