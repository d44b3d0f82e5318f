// The oracle (pipeline/eval/oracle.h): the states and statuses of a run read back, and the
// tracker's skin adaptation replayed from them.
#include "pipeline/eval/oracle.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "../common/synthetic_recording.h"
#include "../common/temp_dir.h"
#include "drivers/recording/truth_csv.h"
#include "model/body_model.h"

namespace hmc::pipeline {
namespace {

TEST(Oracle, ReadsTheStatesOfAPoseFile) {
  const test_support::TempDir dir("hmc_oracle_");
  const std::filesystem::path file = dir.path() / "poses.jsonl";
  {
    std::ofstream out(file);
    out << R"({"seq":3,"status":"tracking","state":[0,1,2,3,4,5,6,7,8,9,10,11,12,13]})"
        << "\n"
        << R"({"seq":4,"status":"lost","state":[1,1,1,1,1,1,1,1,1,1,1,1,1,1]})"
        << "\n";
  }
  const std::map<uint64_t, model::State> states = read_tracked_poses(file).states;
  ASSERT_EQ(states.size(), 2u);
  EXPECT_EQ(states.at(3)[13], 13.0);
  EXPECT_EQ(states.at(4)[0], 1.0);
  const TrackedPoses poses = read_tracked_poses(file);
  EXPECT_EQ(poses.tracking, std::set<uint64_t>{3});
  EXPECT_EQ(poses.lost, std::set<uint64_t>{4});
  {
    std::ofstream out(file);
    out << R"({"seq":5,"state":[1,2]})"
        << "\n";
  }
  EXPECT_THROW(read_tracked_poses(file), std::runtime_error);
}

/// The message of the std::runtime_error (or subclass) `f` throws, "" if it throws none.
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Oracle, RefusesAnEmptyPoseFileNamingIt) {
  const test_support::TempDir dir("hmc_oracle_");
  const std::filesystem::path file = dir.path() / "poses.jsonl";
  std::ofstream(file) << "\n";
  EXPECT_NE(error_of([&] { read_tracked_poses(file); }).find(file.string() + ": no pose"),
            std::string::npos);
}

// Truth and poses that score nothing are refused with a message naming the file; truth with
// some rows all NaN (the person out of view) and poses of part of the recording still score.
TEST(Oracle, RefusesInputsThatScoreNothingAndScoresPartialOnes) {
  namespace fs = std::filesystem;
  const fs::path made =
      test_support::synthesize(fs::path(::testing::TempDir()) / "hmc_oracle_test" / "partial4",
                               "--procedural wave --seed 2 --frames 4");
  ASSERT_FALSE(made.empty()) << "hmc-synth could not generate a sequence";
  // A copy, as its truth.csv is rewritten (the made one is shared by later runs).
  const test_support::TempDir dir("hmc_oracle_");
  const fs::path recording = dir.path() / "rec";
  fs::copy(made, recording, fs::copy_options::recursive);
  const TrackerConfig config =
      load_tracker_config(fs::path(HMC_SOURCE_DIR) / "config/default.yaml");
  const fs::path config_dir = fs::path(HMC_SOURCE_DIR) / "config";
  const fs::path truth_file = recording / "truth.csv";
  std::vector<drivers::TruthRow> truth = drivers::read_truth_csv(truth_file);
  ASSERT_EQ(truth.size(), 4u);
  const std::vector<drivers::TruthRow> original = truth;
  for (Eigen::Vector3d& p : truth[1].joints_W) p.setConstant(std::nan(""));
  drivers::write_truth_csv(truth_file, truth);

  const OracleReport floor_only = run_oracle(config, config_dir, recording, {});
  ASSERT_EQ(floor_only.frames, 3);  // seq 1 has no finite joint, so it is not fitted
  for (const OracleFrame& f : floor_only.per_frame) EXPECT_NE(f.seq, truth[1].seq);

  // Poses of seqs 0..2: the one of seq 1 is not scored (no truth), and the report says so.
  TrackedPoses poses;
  poses.file = "run/poses.jsonl";
  for (int i = 0; i < 3; ++i) {
    poses.states[truth[static_cast<std::size_t>(i)].seq] = floor_only.per_frame[0].truth_fit.state;
    poses.lines[truth[static_cast<std::size_t>(i)].seq] = i + 1;
  }
  const OracleReport part = run_oracle(config, config_dir, recording, poses);
  EXPECT_EQ(part.frames, 3);
  EXPECT_EQ(part.frames_with_estimate, 2);
  EXPECT_EQ(part.poses, 3);
  EXPECT_NE(format_oracle_report(part).find("2 with an estimate: 2 of the 3 poses given"),
            std::string::npos)
      << format_oracle_report(part);

  // A pose of a seq the recording lacks: another recording's poses.
  TrackedPoses other = poses;
  other.states[777] = poses.states.begin()->second;
  other.lines[777] = 4;
  EXPECT_NE(error_of([&] {
              run_oracle(config, config_dir, recording, other);
            }).find("run/poses.jsonl:4: seq 777 is not a frame of"),
            std::string::npos);
  // Poses only of a frame without truth compare nothing.
  TrackedPoses unscored;
  unscored.file = poses.file;
  unscored.states[truth[1].seq] = poses.states.begin()->second;
  EXPECT_NE(error_of([&] {
              run_oracle(config, config_dir, recording, unscored);
            }).find("run/poses.jsonl: none of its 1 poses"),
            std::string::npos);
  // A dump of a frame beyond the recording, or of one without truth, is the caller's mistake.
  EXPECT_THROW(run_oracle(config, config_dir, recording, {}, 99), OracleDumpError);
  EXPECT_THROW(run_oracle(config, config_dir, recording, {}, truth[1].seq), OracleDumpError);

  // Truth all NaN, or of no frame of the recording: nothing to score.
  for (drivers::TruthRow& row : truth) {
    for (Eigen::Vector3d& p : row.joints_W) p.setConstant(std::nan(""));
  }
  drivers::write_truth_csv(truth_file, truth);
  EXPECT_NE(error_of([&] {
              run_oracle(config, config_dir, recording, {});
            }).find(truth_file.string() + ": no finite truth rows"),
            std::string::npos);
  std::vector<drivers::TruthRow> shifted = original;
  for (drivers::TruthRow& row : shifted) row.seq += 1000;
  drivers::write_truth_csv(truth_file, shifted);
  EXPECT_NE(error_of([&] {
              run_oracle(config, config_dir, recording, {});
            }).find(truth_file.string() + ": none of its 4 finite truth rows"),
            std::string::npos);
}

// With the run's statuses the oracle adapts the skin model as the tracker did: the same skin
// terms as the generic model until the first learnt chroma is due (warm-up plus the pipeline
// lag), other ones after it in the cluttered room, and the generic ones again once the run says
// the track was lost.
TEST(Oracle, ReplaysTheTrackersSkinAdaptationFromTheRunsStatuses) {
  const std::filesystem::path recording = test_support::synthesize(
      std::filesystem::path(::testing::TempDir()) / "hmc_oracle_test" / "skin16",
      "--procedural wave --scene cluttered --subject 2 --seed 4 --frames 16");
  ASSERT_FALSE(recording.empty()) << "hmc-synth could not generate a sequence";
  TrackerConfig config =
      load_tracker_config(std::filesystem::path(HMC_SOURCE_DIR) / "config/default.yaml");
  const std::filesystem::path config_dir = std::filesystem::path(HMC_SOURCE_DIR) / "config";
  const OracleReport floor_only = run_oracle(config, config_dir, recording, {});
  ASSERT_EQ(floor_only.per_frame.size(), 16u);
  EXPECT_TRUE(floor_only.skin_adaptation_not_replayed);
  // The truth fits as the "estimates", tracking throughout, then lost from frame 12 on.
  TrackedPoses poses;
  for (const OracleFrame& f : floor_only.per_frame) {
    poses.states[f.seq] = f.truth_fit.state;
    (f.seq < 12 ? poses.tracking : poses.lost).insert(f.seq);
  }
  TrackedPoses without_statuses;
  without_statuses.states = poses.states;
  const uint64_t dumped = floor_only.per_frame[5].seq;
  const OracleReport generic = run_oracle(config, config_dir, recording, without_statuses, dumped);
  const OracleReport adapted = run_oracle(config, config_dir, recording, poses);
  // The dump is handed back, not written: the marked left image and the blob list.
  EXPECT_FALSE(floor_only.dump.has_value());
  ASSERT_TRUE(generic.dump.has_value());
  EXPECT_EQ(generic.dump->seq, dumped);
  ASSERT_FALSE(generic.dump->images.empty());
  EXPECT_EQ(generic.dump->images.back().first, "left");
  EXPECT_EQ(generic.dump->images.back().second.type(), CV_8UC3);
  ASSERT_GE(generic.dump->lines.size(), 2u);
  const std::string header = fmt::format("frame {}: ", dumped);
  EXPECT_TRUE(std::any_of(generic.dump->lines.begin(), generic.dump->lines.end(),
                          [&](const std::string& l) { return l.rfind(header, 0) == 0; }));
  EXPECT_TRUE(generic.skin_adaptation_not_replayed);
  EXPECT_FALSE(generic.skin_adaptation_replayed);
  EXPECT_TRUE(adapted.skin_adaptation_replayed);
  EXPECT_FALSE(adapted.skin_adaptation_not_replayed);
  ASSERT_EQ(adapted.per_frame.size(), generic.per_frame.size());
  const int sd = static_cast<int>(cues::Cue::kSkin);
  const int lag = config.run.max_in_flight;
  const int first_possible = config.cues.skin_adapt.warmup_frames - 1 + lag;
  int adapted_frames = 0, differ = 0;
  for (int i = 0; i < static_cast<int>(adapted.per_frame.size()); ++i) {
    const OracleFrame& a = adapted.per_frame[static_cast<std::size_t>(i)];
    const OracleFrame& g = generic.per_frame[static_cast<std::size_t>(i)];
    EXPECT_FALSE(g.skin_adapted);
    // Not before the warm-up's chroma is due, and not once the run's lost frames reach it.
    if (i < first_possible || i >= 12 + lag) {
      EXPECT_FALSE(a.skin_adapted) << "frame " << i;
    }
    if (!a.skin_adapted) {
      EXPECT_EQ(a.estimate_terms.distance[sd], g.estimate_terms.distance[sd]) << "frame " << i;
    } else {
      ++adapted_frames;
      differ += a.estimate_terms.distance[sd] != g.estimate_terms.distance[sd];
    }
  }
  EXPECT_GE(adapted_frames, 3);
  EXPECT_GT(differ, 0);
}

}  // namespace
}  // namespace hmc::pipeline
