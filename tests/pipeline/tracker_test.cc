// The tracker end to end on a short generated sequence (hmc-synth), its config loading, its
// determinism across thread counts and its real-time gate under a deliberately slow stage.
#include "pipeline/tracker/tracker.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "../common/synthetic_recording.h"
#include "core/config.h"
#include "drivers/recording/replay_source.h"
#include "pipeline/tracker/tracker_config.h"

namespace hmc::pipeline {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 30;

fs::path temp_root() {
  static const fs::path root = fs::path(::testing::TempDir()) / "hmc_tracker_test";
  return root;
}

/// A short procedural sequence (the synth engineer's renderer), generated once per run.
const fs::path& recording() {
  static const fs::path dir = test_support::synthesize(
      temp_root() / ("wave" + std::to_string(kFrames)),
      "--procedural wave --scene plain --subject 1 --seed 5 --frames " + std::to_string(kFrames));
  return dir;
}

TrackerConfig base_config() {
  TrackerConfig c = load_tracker_config(fs::path(HMC_SOURCE_DIR) / "config/default.yaml");
  c.log.console = false;
  return c;
}

TrackerOptions options_for(const fs::path& out) {
  fs::remove_all(out);
  fs::create_directories(out);
  TrackerOptions o;
  o.out_dir = out;
  o.config_dir = fs::path(HMC_SOURCE_DIR) / "config";
  o.mode_name = "every-frame";
  o.input_name = recording().string();
  return o;
}

struct RunResult {
  RunSummary summary;
  std::vector<nlohmann::json> poses;
};

RunResult run_tracker(const TrackerConfig& config, const fs::path& out,
                      TrackerOptions options = {}) {
  if (options.out_dir.empty()) options = options_for(out);
  auto source = std::make_unique<drivers::ReplaySource>(recording(), config.replay);
  const std::vector<drivers::TruthRow> truth = source->truth();
  Tracker tracker(config, std::move(source), options, &truth);
  RunResult r;
  r.summary = tracker.run();
  std::ifstream in(out / "poses.jsonl");
  for (std::string line; std::getline(in, line);) r.poses.push_back(nlohmann::json::parse(line));
  return r;
}

class TrackerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(recording().empty())
        << "hmc-synth could not generate a sequence; see "
        << (temp_root() / ("wave" + std::to_string(kFrames) + ".log"));
  }
};

TEST(TrackerConfigTest, MisspeltKeyNamesTheKeyAndTheFile) {
  fs::create_directories(temp_root());
  const fs::path file = temp_root() / "bad.yaml";
  std::ofstream(file) << "run:\n  procesing_width: 320\n";
  try {
    load_tracker_config(file);
    FAIL() << "a misspelt key was accepted";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("procesing_width"), std::string::npos) << what;
    EXPECT_NE(what.find(file.string()), std::string::npos) << what;
  }
}

TEST(TrackerConfigTest, BadOverrideValueNamesTheKey) {
  try {
    load_tracker_config(fs::path(HMC_SOURCE_DIR) / "config/default.yaml",
                        {"filter.particles=many"});
    FAIL() << "a non-numeric particle count was accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("filter.particles"), std::string::npos) << e.what();
  }
}

TEST(TrackerConfigTest, DefaultsLoadAndRoundTrip) {
  const TrackerConfig c = base_config();
  const std::string text = config::dump(c);
  const TrackerConfig again = config::load_string<TrackerConfig>(text, "dump");
  EXPECT_EQ(config::dump(again), text);
}

// Every frame is processed and scored, and the summary's RMS is the RMS of poses.jsonl against
// truth.csv recomputed here independently (per joint, then averaged over the 8 joints).
TEST_F(TrackerTest, ProcessesEveryFrameAndScoresAgainstTruth) {
  TrackerConfig c = base_config();
  c.run.threads = 2;
  const RunResult r = run_tracker(c, temp_root() / "e2e");
  EXPECT_EQ(r.summary.frames_in, static_cast<uint64_t>(kFrames));
  EXPECT_EQ(r.summary.frames_processed, static_cast<uint64_t>(kFrames));
  EXPECT_EQ(r.summary.frames_dropped, 0u);
  ASSERT_EQ(r.poses.size(), static_cast<std::size_t>(kFrames));
  ASSERT_TRUE(r.summary.rms.has_value());
  const drivers::ReplaySource replay(recording());
  double mean = 0.0;
  for (int j = 0; j < model::kJointCount; ++j) {
    double sum_sq = 0.0;
    for (const nlohmann::json& p : r.poses) {
      const auto row = drivers::find_truth(replay.truth(), p["seq"].get<uint64_t>());
      ASSERT_GE(row, 0);
      const Eigen::Vector3d& t = replay.truth()[static_cast<std::size_t>(row)].joints_W[j];
      const auto& e = p["joints"][std::string(model::kJointNames[j])];
      sum_sq += (Eigen::Vector3d(e[0], e[1], e[2]) - t).squaredNorm();
    }
    const double rms = std::sqrt(sum_sq / kFrames);
    // poses.jsonl rounds to 6 significant digits.
    EXPECT_NEAR(r.summary.rms->joints[j].rms_m, rms, 1e-4) << model::kJointNames[j];
    mean += rms / static_cast<double>(model::kJointCount);
  }
  EXPECT_NEAR(r.summary.rms->mean_rms_m, mean, 1e-4);
  const nlohmann::json summary =
      nlohmann::json::parse(std::ifstream(temp_root() / "e2e" / "summary.json"));
  EXPECT_EQ(summary["frames_processed"], kFrames);
  EXPECT_FALSE(summary["rms"].is_null());
  for (const char* key : {"seq", "t_device_ns", "t_capture_ns", "t_estimate_ns", "status", "state",
                          "joints", "spread", "ess", "pan", "tilt"}) {
    EXPECT_TRUE(r.poses[0].contains(key)) << key;
  }
  EXPECT_EQ(r.poses[0]["state"].size(), 14u);
  EXPECT_EQ(r.poses[0]["joints"].size(), 8u);
  EXPECT_LE(r.poses[0]["t_capture_ns"].get<int64_t>(), r.poses[0]["t_estimate_ns"].get<int64_t>());
}

// The acceptance: the track locks within a few frames and stays locked, and the mean
// joint RMS stays under 20 cm. The bound: the paper reports ~12 cm on long sequences; a
// 30-frame sequence includes the initial search (a few frames off by 10-30 cm) in its RMS,
// and a tracker that has not locked, or locks on a hand as the head, scores 40-80 cm.
TEST_F(TrackerTest, LocksOnAndScoresWithinBound) {
  TrackerConfig c = base_config();
  const RunResult r = run_tracker(c, temp_root() / "lock");
  ASSERT_EQ(r.poses.size(), static_cast<std::size_t>(kFrames));
  int first_tracking = -1;
  for (std::size_t i = 0; i < r.poses.size(); ++i) {
    if (r.poses[i]["status"] == "tracking") {
      first_tracking = static_cast<int>(i);
      break;
    }
  }
  ASSERT_GE(first_tracking, 0) << "never locked";
  EXPECT_LT(first_tracking, 10) << "locked too late";
  for (std::size_t i = static_cast<std::size_t>(first_tracking); i < r.poses.size(); ++i) {
    EXPECT_EQ(r.poses[i]["status"], "tracking") << "lost the track at frame " << i;
  }
  ASSERT_TRUE(r.summary.rms.has_value());
  EXPECT_LT(r.summary.rms->mean_rms_m, 0.20);
}

/// Records the commands the gaze stage sends; a unit with generous limits.
class RecordingPanTilt final : public drivers::PanTilt {
 public:
  drivers::CommandResult command(const drivers::PanTiltCommand& cmd) override {
    commands.push_back(cmd);
    return drivers::CommandResult::kQueued;
  }
  drivers::PanTiltState state() const override { return {}; }
  drivers::PanTiltLimits limits() const override {
    drivers::PanTiltLimits l;
    l.pan_min_rad = -2.7;
    l.pan_max_rad = 2.7;
    l.tilt_min_rad = -0.8;
    l.tilt_max_rad = 0.5;
    l.pan_speed_min_rad_s = l.tilt_speed_min_rad_s = 0.001;
    l.pan_speed_max_rad_s = l.tilt_speed_max_rad_s = 2.0;
    l.pan_resolution_rad = l.tilt_resolution_rad = 0.0001;
    return l;
  }
  drivers::PanTiltStats stats() const override { return {}; }
  std::optional<drivers::PanTiltSample> pan_tilt_at(int64_t) const override { return {}; }
  bool wait_for(
      const std::function<bool(const drivers::PanTiltState&, const drivers::PanTiltStats&)>&,
      std::chrono::milliseconds) const override {
    return true;
  }
  bool wait_idle(std::chrono::milliseconds) const override { return true; }

  std::vector<drivers::PanTiltCommand> commands;  // gaze stage only (serial)
};

// With a PTU mount in rig.yaml and a unit attached, the gaze stage aims the head: the person's
// head is above the optical axis (y < 0 in W), so the tilt targets must be positive (up).
TEST_F(TrackerTest, GazeStageSteersTheHeadUpTowardsTheFace) {
  const fs::path rec = temp_root() / "with_ptu";
  if (!fs::exists(rec / "frames.csv")) {
    fs::remove_all(rec);
    fs::copy(recording(), rec, fs::copy_options::recursive);
    std::ofstream(rec / "rig.yaml", std::ios::app)
        << "ptu:\n  T_W_base: {R: [1, 0, 0, 0, 1, 0, 0, 0, 1], T: [0, 0, 0]}\n"
        << "  T_tilt_C: {R: [1, 0, 0, 0, 1, 0, 0, 0, 1], T: [0, 0, 0]}\n";
  }
  TrackerConfig c = base_config();
  TrackerOptions o = options_for(temp_root() / "gaze");
  RecordingPanTilt ptu;
  o.pan_tilt = &ptu;
  auto source = std::make_unique<drivers::ReplaySource>(rec, c.replay);
  Tracker tracker(c, std::move(source), o);
  const RunSummary s = tracker.run();
  EXPECT_EQ(s.frames_processed, static_cast<uint64_t>(kFrames));
  ASSERT_GT(tracker.gaze_commands(), 0u);
  int moves = 0;
  for (const drivers::PanTiltCommand& cmd : ptu.commands) {
    if (cmd.kind != drivers::PanTiltCommand::Kind::kMoveTo) continue;
    ++moves;
    EXPECT_GT(cmd.tilt, 0.0);
    EXPECT_LT(cmd.tilt, 0.5);
    EXPECT_LT(std::abs(cmd.pan), 0.2);  // the person stands on the optical axis
  }
  EXPECT_EQ(static_cast<uint64_t>(moves), tracker.gaze_commands());
}

// Runs `c` for `frames` frames with one worker, then two, and expects the same poses in frame
// order; returns the two-worker run.
RunResult expect_same_for_one_and_two_threads(TrackerConfig c, int frames,
                                              const std::string& name) {
  c.run.max_frames = frames;
  c.run.threads = 1;
  const RunResult one = run_tracker(c, temp_root() / (name + "1"));
  c.run.threads = 2;
  RunResult two = run_tracker(c, temp_root() / (name + "2"));
  EXPECT_EQ(one.poses.size(), static_cast<std::size_t>(frames));
  EXPECT_EQ(two.poses.size(), one.poses.size());
  for (std::size_t i = 0; i < std::min(one.poses.size(), two.poses.size()); ++i) {
    // poses.jsonl is in frame order (the demo had written frames 26 and 27 swapped).
    EXPECT_EQ(two.poses[i]["seq"].get<uint64_t>(), i) << "line " << i;
    for (const char* key : {"seq", "status", "state", "joints", "spread", "ess"}) {
      EXPECT_EQ(one.poses[i][key], two.poses[i][key]) << "frame " << i << " key " << key;
    }
  }
  return two;
}

TEST_F(TrackerTest, EveryFrameOutputIsIdenticalForOneAndTwoThreads) {
  expect_same_for_one_and_two_threads(base_config(), 15, "det");
}

// With the colour cue, each frame's colour cue uses the reference the previous frame's
// appearance stage learnt (the graph's back edge), and its proposals the previous estimate:
// with two workers the next frame's cues run beside the filter, and must still see exactly that.
TEST_F(TrackerTest, TheAppearanceBackEdgeKeepsTheColourCueDeterministic) {
  TrackerConfig c = base_config();
  c.cues.cues = {"ed", "sd", "3d", "c"};
  const RunResult two = expect_same_for_one_and_two_threads(c, 20, "colour");
  const int tracking = static_cast<int>(std::count_if(
      two.poses.begin(), two.poses.end(), [](const auto& p) { return p["status"] == "tracking"; }));
  EXPECT_GT(tracking, 5) << "the colour reference is learnt only once tracking";
  // The colour cue, the proposals and the appearance stage ran as their own stages.
  for (const char* stage : {"cue_c", "proposals", "filter", "appearance", "truth"}) {
    const auto it = std::find_if(two.summary.stages.begin(), two.summary.stages.end(),
                                 [&](const StageSummary& st) { return st.name == stage; });
    ASSERT_NE(it, two.summary.stages.end()) << stage;
    EXPECT_EQ(it->ms.count, 20) << stage;
  }
}

// Realtime replay 50 times faster than recorded, with the filter stage made slow: the gate
// must drop stale frames (every frame is either processed or dropped) instead of queueing.
TEST_F(TrackerTest, RealtimeDropsFramesWhenTheGraphIsSlow) {
  TrackerConfig c = base_config();
  c.run.mode = RunMode::kRealtime;
  c.replay.realtime = true;
  c.replay.speed = 50.0;
  TrackerOptions o = options_for(temp_root() / "rt");
  o.mode_name = "realtime";
  o.filter_hook = [](uint64_t) { std::this_thread::sleep_for(std::chrono::milliseconds(30)); };
  const RunResult r = run_tracker(c, temp_root() / "rt", o);
  EXPECT_EQ(r.summary.frames_in, static_cast<uint64_t>(kFrames));
  EXPECT_GT(r.summary.frames_dropped, 0u);
  EXPECT_LT(r.summary.frames_processed, r.summary.frames_in);
  EXPECT_EQ(r.summary.frames_processed + r.summary.frames_dropped + r.summary.frames_failed,
            r.summary.frames_in);
  // The last frame of the input is never dropped: latest wins.
  ASSERT_FALSE(r.poses.empty());
  EXPECT_EQ(r.poses.back()["seq"].get<uint64_t>(),
            drivers::ReplaySource(recording()).rows().back().seq);
}

}  // namespace
}  // namespace hmc::pipeline
