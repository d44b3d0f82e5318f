// The oracle (pipeline/eval/oracle.h): the states and statuses of a run read back, and the
// tracker's skin adaptation replayed from them.
#include "pipeline/eval/oracle.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "../common/synthetic_recording.h"
#include "../common/temp_dir.h"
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
