// hmc-track as a process: exit codes and messages for bad config and damaged input, and a
// clean end with summary.json on SIGTERM.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "../common/run_tool.h"
#include "../common/synthetic_recording.h"
#include "drivers/recording/truth_csv.h"
#include "model/calibration.h"

namespace {

namespace fs = std::filesystem;

const fs::path kRoot = fs::path(::testing::TempDir()) / "hmc_track_tool_test";
const std::string kTrack = std::string(HMC_BINARY_DIR) + "/tools/hmc-track";
const std::string kConfig = std::string(HMC_SOURCE_DIR) + "/config/default.yaml";

const fs::path& recording() {
  static const fs::path dir =
      hmc::test_support::synthesize(kRoot / "rec45", "--procedural wave --frames 45 --seed 2");
  return dir;
}

using Result = hmc::test_support::ToolOutput;
using Output = hmc::test_support::ToolOutput;

/// Runs hmc-track with `args`; its exit code, stdout and stderr.
Output run_track_output(const std::vector<std::string>& args) {
  return hmc::test_support::run_tool(kTrack, args, kRoot);
}
Result run_track(const std::vector<std::string>& args) { return run_track_output(args); }

// --print-config needs no input or output: it prints every key, commented, and exits.
TEST(TrackTool, PrintConfigPrintsEveryKeyWithItsDocAndRange) {
  const Output r = run_track_output({"--print-config"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("\nfilter:\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  # Particles per layer when `budget` is 0, count."), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("\n  particles: 800  # range [2, 1000000]\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  mode: every-frame  # one of: every-frame, realtime\n"), std::string::npos)
      << r.out;
}

// What --print-config prints is the effective config, and --config loads it back to the same.
TEST(TrackTool, PrintConfigAppliesOverridesAndLoadsBack) {
  const Output first =
      run_track_output({"--print-config", "--config", kConfig, "--set", "filter.particles=123",
                        "--set", "cues.cues=[ed, c]", "--set", "gaze.deadband_rad=0.1234567"});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_NE(first.out.find("  particles: 123  #"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("  cues: [ed, c]\n"), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("  deadband_rad: 0.1234567  #"), std::string::npos) << first.out;
  const fs::path printed = kRoot / "printed.yaml";
  std::ofstream(printed) << first.out;
  const Output again = run_track_output({"--print-config", "--config", printed.string()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.out, first.out);
}

// One source of defaults: the in-class defaults are the shipped settings, and
// config/default.yaml only repeats the few a user is expected to edit.
TEST(TrackTool, TheShippedConfigChangesNoDefault) {
  const Output with = run_track_output({"--print-config", "--config", kConfig});
  const Output without = run_track_output({"--print-config"});
  ASSERT_EQ(with.exit_code, 0) << with.err;
  ASSERT_EQ(without.exit_code, 0) << without.err;
  EXPECT_EQ(with.out, without.out);
}

TEST(TrackTool, PrintConfigNamesABadKey) {
  const Output r = run_track_output({"--print-config", "--set", "filter.partcles=1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("filter.partcles"), std::string::npos) << r.err;
}

// Tracking still needs a config, an input and an output directory.
TEST(TrackTool, TrackingNeedsConfigInputAndOut) {
  Output r = run_track_output({"--replay", "/nonexistent", "--out", (kRoot / "o0").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--config FILE is required"), std::string::npos) << r.err;
  r = run_track_output({"--config", kConfig, "--out", (kRoot / "o0").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--replay DIR or --live is required"), std::string::npos) << r.err;
  r = run_track_output({"--config", kConfig, "--replay", "/nonexistent"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--out DIR is required"), std::string::npos) << r.err;
}

TEST(TrackTool, MisspeltConfigKeyExitsWithTheKeyAndFile) {
  fs::create_directories(kRoot);
  const fs::path bad = kRoot / "bad.yaml";
  std::ofstream(bad) << "filter:\n  partcles: 100\n";
  const Result r = run_track(
      {"--config", bad.string(), "--replay", "/nonexistent", "--out", (kRoot / "o1").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("partcles"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
}

TEST(TrackTool, MissingRecordingExitsWithAClearMessage) {
  const Result r = run_track({"--config", kConfig, "--replay", (kRoot / "nothing").string(),
                              "--out", (kRoot / "o2").string()});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("cannot open the input"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing"), std::string::npos) << r.err;
}

TEST(TrackTool, DamagedFramesCsvExitsNamingTheFileAndLine) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const fs::path damaged = kRoot / "damaged";
  fs::remove_all(damaged);
  fs::copy(recording(), damaged, fs::copy_options::recursive);
  { std::ofstream(damaged / "frames.csv", std::ios::app) << "12,not-a-number,0,0,0,a.png,b.png\n"; }
  const Result r = run_track(
      {"--config", kConfig, "--replay", damaged.string(), "--out", (kRoot / "o3").string()});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("frames.csv"), std::string::npos) << r.err;
}

// The log says whether the rig gives the floor the pelvis prior uses (hmc-synth writes one).
TEST(TrackTool, SaysWhetherTheRigGivesAFloor) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  Result r = run_track({"--config", kConfig, "--replay", recording().string(), "--out",
                        (kRoot / "o6").string(), "--max-frames", "2"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("floor 1.30 m below W's origin: the pelvis is kept 0.30 m above it"),
            std::string::npos)
      << r.err;
  const fs::path no_floor = kRoot / "no_floor";
  fs::remove_all(no_floor);
  fs::copy(recording(), no_floor, fs::copy_options::recursive);
  hmc::model::StereoCalibration rig = hmc::model::load_stereo_calibration(no_floor / "rig.yaml");
  ASSERT_TRUE(rig.floor.has_value()) << "hmc-synth writes the rendered floor";
  rig.floor.reset();
  hmc::model::save_stereo_calibration(rig, no_floor / "rig.yaml");
  r = run_track({"--config", kConfig, "--replay", no_floor.string(), "--out",
                 (kRoot / "o7").string(), "--max-frames", "2"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("the rig gives no floor"), std::string::npos) << r.err;
}

TEST(TrackTool, TruncatedImageIsNamedOrSkippedAndCounted) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const fs::path damaged = kRoot / "truncated";
  fs::remove_all(damaged);
  fs::copy(recording(), damaged, fs::copy_options::recursive);
  const fs::path png = damaged / "left" / "000003.png";
  fs::resize_file(png, fs::file_size(png) / 2);
  // Strict (replay.fail_on_damaged): refuse the recording, naming the image.
  Result r = run_track({"--config", kConfig, "--replay", damaged.string(), "--out",
                        (kRoot / "o4").string(), "--set", "replay.fail_on_damaged=true"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("000003.png"), std::string::npos) << r.err;
  // Tolerant: the frame is skipped, counted in the summary, and the run completes.
  r = run_track({"--config", kConfig, "--replay", damaged.string(), "--out",
                 (kRoot / "o5").string(), "--max-frames", "10", "--set",
                 "replay.fail_on_damaged=false"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(kRoot / "o5" / "summary.json"));
  EXPECT_EQ(s["frames_damaged"], 1);
  EXPECT_EQ(s["frames_processed"], 10);
}

// An overlay video opens at the first frame and the trace is written after the last: a path
// that cannot take them made every frame "failed" with exit 0 (overlay), or failed after the
// whole run and lost summary.json (trace). Both now fail before any frame.
TEST(TrackTool, UnwritableOverlayOrTraceFailsBeforeTheRun) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  for (const auto& [flag, path, what] :
       {std::tuple{"--overlay", "/proc/overlay.avi", "--overlay video"},
        std::tuple{"--trace", "/proc/hmc-none/trace.json", "--trace file"}}) {
    const fs::path out = kRoot / (std::string("unwritable") + flag);
    fs::remove_all(out);
    const Result r = run_track({"--config", kConfig, "--replay", recording().string(), "--out",
                                out.string(), "--max-frames", "3", flag, path});
    EXPECT_EQ(r.exit_code, 1) << flag << ": " << r.err;
    EXPECT_NE(r.err.find(std::string(path) + ": cannot write the " + what), std::string::npos)
        << r.err;
    EXPECT_EQ(fs::file_size(out / "poses.jsonl"), 0u) << flag << ": frames ran first";
  }
}

// getaddrinfo takes port 99999 and sends to 99999 mod 65536.
TEST(TrackTool, PublishPortBeyond65535IsAUsageError) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const Result r = run_track({"--config", kConfig, "--replay", recording().string(), "--out",
                              (kRoot / "publish").string(), "--max-frames", "2", "--publish",
                              "udp://127.0.0.1:99999"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("the port '99999' is not a number in [1, 65535]"), std::string::npos)
      << r.err;
}

// truth.csv shifted so that no seq matches printed a table of 0.0 cm, a perfect score.
TEST(TrackTool, TruthThatMatchesNoFrameIsNotAPerfectScore) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const fs::path shifted = kRoot / "shifted_truth";
  fs::remove_all(shifted);
  fs::copy(recording(), shifted, fs::copy_options::recursive);
  std::vector<hmc::drivers::TruthRow> rows = hmc::drivers::read_truth_csv(shifted / "truth.csv");
  for (auto& row : rows) row.seq += 100000;
  hmc::drivers::write_truth_csv(shifted / "truth.csv", rows);
  const Output r = run_track_output({"--config", kConfig, "--replay", shifted.string(), "--out",
                                     (kRoot / "o8").string(), "--max-frames", "3"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("RMS error: truth.csv scored no joint in 0 frames"), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("mean                        0.0"), std::string::npos) << r.out;
}

// The skin and colour cues on a greyscale recording find nothing; the run says so.
TEST(TrackTool, GreyscaleRecordingWarnsThatTheColourCuesSeeNoColour) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const fs::path grey = kRoot / "grey";
  fs::remove_all(grey);
  fs::copy(recording(), grey, fs::copy_options::recursive);
  for (const char* side : {"left", "right"}) {
    for (const auto& e : fs::directory_iterator(grey / side)) {
      const cv::Mat bgr = cv::imread(e.path().string(), cv::IMREAD_COLOR);
      ASSERT_FALSE(bgr.empty()) << e.path();
      cv::Mat g;
      cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
      ASSERT_TRUE(cv::imwrite(e.path().string(), g));
    }
  }
  Result r = run_track({"--config", kConfig, "--replay", grey.string(), "--out",
                        (kRoot / "o9").string(), "--max-frames", "2", "--cues", "ed,sd,3d"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("the input's images are greyscale but cues ed,sd,3d need colour"),
            std::string::npos)
      << r.err;
  r = run_track({"--config", kConfig, "--replay", grey.string(), "--out", (kRoot / "o10").string(),
                 "--max-frames", "2", "--cues", "ed"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("greyscale"), std::string::npos) << r.err;
}

TEST(TrackTool, SigtermEndsCleanlyAndWritesTheSummary) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth could not generate a sequence";
  const fs::path out = kRoot / "sigterm";
  fs::remove_all(out);
  int err_pipe[2];
  ASSERT_EQ(pipe(err_pipe), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    dup2(err_pipe[1], STDERR_FILENO);
    close(err_pipe[0]);
    // Realtime replay paced by the recording's own timestamps at 1/20 speed: 45 frames take
    // 30 s, so the signal lands mid-run however slowly a loaded machine gets to the first
    // status line (at half speed, 3 s, a busy CI machine once let the replay end first).
    execl(kTrack.c_str(), kTrack.c_str(), "--config", kConfig.c_str(), "--replay",
          recording().c_str(), "--out", out.c_str(), "--realtime", "--set", "replay.speed=0.05",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(err_pipe[1]);
  // Block on the child's log until its first status line: the graph is running by then.
  std::string log;
  char buf[512];
  while (log.find("status:") == std::string::npos) {
    const ssize_t n = read(err_pipe[0], buf, sizeof buf);
    if (n <= 0) break;
    log.append(buf, static_cast<std::size_t>(n));
  }
  ASSERT_NE(log.find("status:"), std::string::npos) << log;
  kill(pid, SIGTERM);
  while (read(err_pipe[0], buf, sizeof buf) > 0) {
  }
  close(err_pipe[0]);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_TRUE(s["interrupted"].get<bool>());
  EXPECT_GT(s["frames_processed"].get<int>(), 0);
  EXPECT_LT(s["frames_in"].get<int>(), 45);
}

}  // namespace
