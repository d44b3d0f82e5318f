// The benchmark's metrics (issue 25) on hand-made runs whose errors are known: RMS, median and
// 90th percentile, gross failures and false confidence, frames to the first lock, the merge of
// seeded runs, the split's summary and its breakdown by factor, and the closing line.
#include "pipeline/eval/benchmark.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>

namespace hmc::pipeline {
namespace {

// A frame whose every joint is `error_m` off along x, with the given status.
FrameResult frame(int64_t seq, double error_m, pf::TrackStatus status) {
  FrameResult f;
  f.seq = seq;
  f.status = status;
  f.has_truth = true;
  for (int j = 0; j < kJointCount; ++j) {
    f.truth[j] = Eigen::Vector3d(0.1 * j, -0.2, 2.5);
    f.estimate[j] = f.truth[j] + Eigen::Vector3d(error_m, 0, 0);
  }
  return f;
}

// Ten frames: two searching at 1 m, then tracking at 0.15 .. 0.85 m (0.55 on gross).
RunResult known_run() {
  RunResult run;
  run.frames.push_back(frame(0, 1.0, pf::TrackStatus::kSearching));
  run.frames.push_back(frame(1, 1.0, pf::TrackStatus::kSearching));
  for (int i = 0; i < 8; ++i) {
    run.frames.push_back(frame(2 + i, 0.15 + 0.1 * i, pf::TrackStatus::kTracking));
  }
  return run;
}

TEST(Benchmark, ClipFiguresOfAKnownRun) {
  const ClipScore c = score_clip(known_run(), "dev-1", {});
  EXPECT_EQ(c.frames, 10);
  EXPECT_EQ(c.estimated_frames, 10);
  // Every joint has the same errors, so the RMS is sqrt(mean of squares) over the 10 frames.
  double sq = 2.0;
  for (int i = 0; i < 8; ++i) sq += (0.15 + 0.1 * i) * (0.15 + 0.1 * i);
  EXPECT_NEAR(c.rms_m, std::sqrt(sq / 10), 1e-9);
  // Sorted errors 0.15 .. 0.85, 1, 1: the median is (0.55 + 0.65) / 2, the p90 at 0.9 * 9.
  EXPECT_NEAR(c.median_m, 0.6, 1e-9);
  EXPECT_NEAR(c.p90_m, 1.0, 1e-9);
  EXPECT_EQ(c.gross_frames, 6);            // 1, 1, 0.55, 0.65, 0.75, 0.85
  EXPECT_EQ(c.false_confident_frames, 4);  // 0.55 .. 0.85 while tracking
  EXPECT_EQ(c.tracking_frames, 8);
  EXPECT_EQ(c.frames_to_lock, 2);
  EXPECT_DOUBLE_EQ(c.gross_share(), 0.6);
  EXPECT_DOUBLE_EQ(c.false_confident_share(), 0.4);
}

TEST(Benchmark, AFrameWithoutAFiniteEstimateIsAGrossFailureOutsideTheRms) {
  RunResult run = known_run();
  run.frames[5].estimate[3].x() = std::nan("");
  const ClipScore c = score_clip(run, "dev-1", {});
  EXPECT_EQ(c.estimated_frames, 9);
  EXPECT_EQ(c.gross_frames, 7);  // frame 5 (0.35 m) has no error now
  EXPECT_EQ(c.false_confident_frames, 5);
  EXPECT_TRUE(std::isfinite(c.rms_m));
}

TEST(Benchmark, FramesWithoutTruthAreNotScoredAndNoTruthIsAnError) {
  RunResult run = known_run();
  run.frames[0].has_truth = false;
  EXPECT_EQ(score_clip(run, "x", {}).frames, 9);
  for (FrameResult& f : run.frames) f.has_truth = false;
  EXPECT_THROW(score_clip(run, "x", {}), std::invalid_argument);
}

// A person who walked out of the frame cannot be scored for error; tracking there is false
// confidence (the track follows something else), searching is right.
TEST(Benchmark, OutOfViewFramesAreNotScoredButTrackingThereIsFalseConfidence) {
  RunResult run = known_run();
  // Truth at 2.5 m ahead (joints 0.1 m apart) is in view of the default head.
  const model::StereoCalibration calib = model::default_stereo_calibration();
  const auto no_ptu = [](int64_t) { return std::pair<double, double>{0.0, 0.0}; };
  mark_out_of_view(calib, no_ptu, run);
  for (const FrameResult& f : run.frames) EXPECT_TRUE(f.in_view) << f.seq;
  // Frames 1 (searching, 1 m off) and 9 (tracking, 0.85 m off) walk 3 m to the side, frame 2
  // (tracking, 0.15 m off) behind the head.
  for (const int i : {1, 9}) {
    for (Eigen::Vector3d& p : run.frames[i].truth) p.x() += 3.0;
  }
  for (Eigen::Vector3d& p : run.frames[2].truth) p.z() = -0.5;
  mark_out_of_view(calib, no_ptu, run);
  EXPECT_FALSE(run.frames[1].in_view);
  EXPECT_FALSE(run.frames[2].in_view);
  EXPECT_FALSE(run.frames[9].in_view);
  const ClipScore c = score_clip(run, "dev-1", {});
  EXPECT_EQ(c.frames, 10);
  EXPECT_EQ(c.out_of_view_frames, 3);
  EXPECT_EQ(c.estimated_frames, 7);
  EXPECT_EQ(c.gross_frames, 4);            // 1, 0.55, 0.65, 0.75
  EXPECT_EQ(c.false_confident_frames, 5);  // 0.55 .. 0.75 while tracking, and frames 2 and 9
  EXPECT_DOUBLE_EQ(c.gross_share(), 4.0 / 7.0);
  EXPECT_DOUBLE_EQ(c.false_confident_share(), 0.5);
  const BenchmarkSummary s = summarize({c});
  EXPECT_DOUBLE_EQ(s.out_of_view_share, 0.3);
  EXPECT_DOUBLE_EQ(s.gross_share, 4.0 / 7.0);
}

TEST(Benchmark, ANeverLockedRunHasNoLockFrame) {
  RunResult run;
  for (int i = 0; i < 5; ++i) run.frames.push_back(frame(i, 2.0, pf::TrackStatus::kSearching));
  const ClipScore c = score_clip(run, "x", {});
  EXPECT_EQ(c.frames_to_lock, -1);
  EXPECT_EQ(c.gross_frames, 5);
  EXPECT_EQ(c.false_confident_frames, 0);
}

TEST(Benchmark, SeededRunsMergeIntoMeansAndSums) {
  ClipScore a = score_clip(known_run(), "x", {}), b = a;
  b.rms_m = a.rms_m + 0.2;
  b.frames_to_lock = 6;
  const ClipScore m = merge_runs({a, b});
  EXPECT_NEAR(m.rms_m, a.rms_m + 0.1, 1e-12);
  EXPECT_EQ(m.frames, 20);
  EXPECT_EQ(m.gross_frames, 12);
  EXPECT_EQ(m.frames_to_lock, 4);
}

TEST(Benchmark, SummaryAndBreakdownByFactor) {
  ClipFactors near{1, "plain", "none", "none", "adult", 1.5};
  ClipFactors far{6, "skin_like", "table", "walking", "child", 3.5};
  ClipScore a, b, c;
  a.name = "a", a.factors = near, a.frames = 100, a.rms_m = 0.10, a.gross_frames = 0,
  a.frames_to_lock = 3;
  b.name = "b", b.factors = near, b.frames = 100, b.rms_m = 0.20, b.gross_frames = 10,
  b.false_confident_frames = 5, b.frames_to_lock = 5;
  c.name = "c", c.factors = far, c.frames = 100, c.rms_m = 0.90, c.gross_frames = 50,
  c.false_confident_frames = 50, c.frames_to_lock = -1;
  const BenchmarkSummary s = summarize({a, b, c});
  EXPECT_EQ(s.clips, 3);
  EXPECT_NEAR(s.rms_mean_m, 0.4, 1e-12);
  EXPECT_NEAR(s.rms_median_m, 0.2, 1e-12);
  EXPECT_NEAR(s.rms_p90_m, 0.2 + 0.8 * 0.7, 1e-12);  // position 1.8 between 0.2 and 0.9
  EXPECT_NEAR(s.gross_share, 60.0 / 300, 1e-12);
  EXPECT_NEAR(s.false_confident_share, 55.0 / 300, 1e-12);
  EXPECT_EQ(s.never_locked, 1);
  EXPECT_NEAR(s.frames_to_lock_mean, 4.0, 1e-12);
  const auto find = [&](const std::string& factor, const std::string& value) {
    for (const GroupScore& g : s.groups) {
      if (g.factor == factor && g.value == value) return g;
    }
    ADD_FAILURE() << "no group " << factor << " = " << value;
    return GroupScore{};
  };
  EXPECT_EQ(find("skin type", "I").clips, 2);
  EXPECT_NEAR(find("skin type", "I").rms_mean_m, 0.15, 1e-12);
  EXPECT_NEAR(find("skin type", "VI").rms_mean_m, 0.9, 1e-12);
  EXPECT_NEAR(find("distance", "1.2-2 m").gross_share, 0.05, 1e-12);
  EXPECT_NEAR(find("distance", "3-4 m").false_confident_share, 0.5, 1e-12);
  EXPECT_EQ(find("room", "skin_like").clips, 1);
  EXPECT_EQ(find("occlusion", "table").clips, 1);
  EXPECT_EQ(find("bystander", "walking").clips, 1);
  EXPECT_EQ(find("person", "child").clips, 1);
  // Skin types are listed by phototype, I before VI.
  int first_i = -1, first_vi = -1;
  for (std::size_t i = 0; i < s.groups.size(); ++i) {
    if (s.groups[i].value == "I" && first_i < 0) first_i = static_cast<int>(i);
    if (s.groups[i].value == "VI" && first_vi < 0) first_vi = static_cast<int>(i);
  }
  EXPECT_LT(first_i, first_vi);

  const std::string text = format_benchmark("test", {a, b, c}, s);
  const std::string last = text.substr(text.rfind("benchmark test:"));
  EXPECT_EQ(last,
            "benchmark test: mean RMS 40.0 cm, median 20.0 cm, p90 76.0 cm, gross 20.0 %, "
            "false-confident 18.3 % over 3 clips\n");
  const std::string csv = benchmark_csv({a, b, c});
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  EXPECT_NE(csv.find("c,3.500,3-4 m,6,child,skin_like,table,walking,100"), std::string::npos);
}

TEST(Benchmark, QuantileInterpolatesBetweenOrderStatistics) {
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(quantile({7}, 0.9), 7.0);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
  EXPECT_EQ(distance_group(1.99), "1.2-2 m");
  EXPECT_EQ(distance_group(2.0), "2-3 m");
  EXPECT_EQ(distance_group(4.2), "3-4 m");
}

}  // namespace
}  // namespace hmc::pipeline
