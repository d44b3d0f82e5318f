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
#include <string>
#include <vector>

#include "../common/synthetic_recording.h"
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

struct Result {
  int exit_code = -1;
  std::string err;
};

/// Runs hmc-track with `args`, stderr captured; exit code of the process.
Result run_track(const std::vector<std::string>& args) {
  const fs::path err_file = kRoot / ("stderr" + std::to_string(::getpid()) + ".txt");
  std::string cmd = kTrack;
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " > /dev/null 2> " + err_file.string();
  const int status = std::system(cmd.c_str());
  Result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  r.err.assign(std::istreambuf_iterator<char>(in), {});
  return r;
}

struct Output {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs hmc-track with `args`; its exit code, stdout and stderr.
Output run_track_output(const std::vector<std::string>& args) {
  fs::create_directories(kRoot);
  const fs::path out_file = kRoot / ("stdout" + std::to_string(::getpid()) + ".txt");
  const fs::path err_file = kRoot / ("stderr" + std::to_string(::getpid()) + ".txt");
  std::string cmd = kTrack;
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " > " + out_file.string() + " 2> " + err_file.string();
  const int status = std::system(cmd.c_str());
  Output r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream out(out_file);
  r.out.assign(std::istreambuf_iterator<char>(out), {});
  std::ifstream err(err_file);
  r.err.assign(std::istreambuf_iterator<char>(err), {});
  return r;
}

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
