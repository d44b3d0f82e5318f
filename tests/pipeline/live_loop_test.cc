// The closed loop with no hardware, end to end: hmc-fake-rig --ptu serves a synthetic
// recording as two GigE Vision cameras (Aravis' fake camera, real GVCP/GVSP) and simulates a
// PTU-D46 on a pseudo-terminal, rendering each frame at the simulated head's angles;
// hmc-track --live opens both through the rig file the fake rig wrote, tracks, steers the head
// and records what it saw. Everything runs in a private network namespace: main() re-executes
// this binary under tools/run-in-netns.sh.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <limits.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "../common/netns.h"
#include "drivers/recording/replay_source.h"
#include "model/calibration.h"
#include "sim/fake_rig/fake_rig.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;

const std::string kBin = std::string(HMC_BINARY_DIR) + "/tools/";
const std::string kConfig = std::string(HMC_SOURCE_DIR) + "/config/default.yaml";

fs::path work_dir() {
  static const fs::path d = [] {
    const fs::path p = fs::temp_directory_path() / ("hmc_live_loop_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

/// A short recording of a person stepping sideways (hmc-synth), made once per process.
const fs::path& recording() {
  static const fs::path dir = [] {
    const fs::path d = work_dir() / "steps";
    const std::string cmd = kBin + "hmc-synth --procedural steps --frames 60 --seed 3 --out " +
                            d.string() + " > " + (work_dir() / "synth.log").string() + " 2>&1";
    return std::system(cmd.c_str()) == 0 ? d : fs::path();
  }();
  return dir;
}

/// hmc-fake-rig as a child process; its stdout is a pipe the test reads lines from.
class FakeRigProcess {
 public:
  explicit FakeRigProcess(const std::vector<std::string>& args) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    const std::string err = (work_dir() / "fake-rig.err").string();
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> argv_s{kBin + "hmc-fake-rig"};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    out_ = ::fdopen(fds[0], "r");
  }
  ~FakeRigProcess() { stop(); }

  /// Blocks until a stdout line starts with `prefix` (returns the rest) or the process ends.
  std::string wait_for_line(const std::string& prefix) {
    char line[4096];
    while (out_ != nullptr && std::fgets(line, sizeof(line), out_) != nullptr) {
      std::string s(line);
      while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
      if (s.rfind(prefix, 0) == 0) return s.substr(prefix.size());
    }
    return {};
  }
  /// SIGTERM and wait; the exit status.
  int stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      pid_ = -1;
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    if (out_ != nullptr) {
      std::fclose(out_);
      out_ = nullptr;
    }
    return status_;
  }
  bool started() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  int status_ = -1;
};

struct ToolRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

ToolRun run_track(const std::vector<std::string>& args, const std::string& name) {
  const fs::path out_file = work_dir() / (name + ".out");
  const fs::path err_file = work_dir() / (name + ".err");
  std::string cmd = "timeout 50 " + kBin + "hmc-track";
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " > " + out_file.string() + " 2> " + err_file.string();
  const int status = std::system(cmd.c_str());
  ToolRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream o(out_file), e(err_file);
  r.out.assign(std::istreambuf_iterator<char>(o), {});
  r.err.assign(std::istreambuf_iterator<char>(e), {});
  return r;
}

// The fake rig's view of a turned head: a pure rotation maps the image by K R K^-1.
TEST(FakeRigView, PanningRightMovesTheSceneLeftByFocalTimesTangent) {
  const cv::Matx33d K(500, 0, 160, 0, 500, 120, 0, 0, 1);
  const double pan = 0.1;
  // The head panned right by `pan`: old camera coordinates into the new camera's, Ry(pan)^T.
  const cv::Matx33d R_now_then(std::cos(pan), 0, -std::sin(pan), 0, 1, 0, std::sin(pan), 0,
                               std::cos(pan));
  const cv::Matx33d H = hmc::sim::rotation_homography(K, R_now_then);
  const cv::Vec3d c = H * cv::Vec3d(160, 120, 1);
  EXPECT_NEAR(c[0] / c[2], 160 - 500 * std::tan(pan), 1e-9);
  EXPECT_NEAR(c[1] / c[2], 120, 1e-9);

  cv::Mat served(240, 320, CV_8UC3, cv::Scalar::all(0)), out;
  served(cv::Rect(158, 118, 5, 5)).setTo(cv::Scalar::all(255));  // a dot at the centre
  hmc::sim::warp_view(served, H, out);
  ASSERT_EQ(out.size(), served.size());
  cv::Point peak;
  cv::Mat grey;
  cv::extractChannel(out, grey, 0);
  cv::minMaxLoc(grey, nullptr, nullptr, nullptr, &peak);
  EXPECT_NEAR(peak.x, 160 - 500 * std::tan(pan), 2.0);
  EXPECT_NEAR(peak.y, 120, 2.0);
  // No rotation: the image is served as recorded.
  hmc::sim::warp_view(served, hmc::sim::rotation_homography(K, cv::Matx33d::eye()), out);
  EXPECT_EQ(cv::norm(out, served, cv::NORM_INF), 0.0);
}

TEST(LiveLoop, TracksSteersTheSimulatedHeadAndRecords) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth failed; see " << work_dir() / "synth.log";
  const fs::path rig_file = work_dir() / "rig.yaml";
  FakeRigProcess fake({"--recording", recording().string(), "--ptu", "--write-rig",
                       rig_file.string(), "--duration", "55"});
  ASSERT_TRUE(fake.started());
  const std::string ptu_port = fake.wait_for_line("ptu: ");
  ASSERT_FALSE(ptu_port.empty()) << "no PTU from hmc-fake-rig; see " << work_dir() / "fake-rig.err";
  ASSERT_EQ(fake.wait_for_line("rig: "), rig_file.string());

  const fs::path out = work_dir() / "out";
  const fs::path recorded = work_dir() / "recorded";
  const ToolRun r = run_track({"--config", kConfig, "--live", "--rig", rig_file.string(), "--out",
                               out.string(), "--max-frames", "90", "--record", recorded.string()},
                              "track");
  EXPECT_EQ(fake.stop(), 0);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("left camera"), std::string::npos) << r.out;  // the final table
  EXPECT_NE(r.out.find("gaze commands"), std::string::npos) << r.out;

  std::ifstream summary_in(out / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(summary_in);
  EXPECT_EQ(s["mode"], "live");
  EXPECT_EQ(s["frames_in"], 90);
  EXPECT_GE(s["frames_processed"].get<int>(), 30);
  // Camera statistics.
  EXPECT_EQ(s["source"]["frames_out"], 90);
  const std::string detail = s["source"]["detail"];
  EXPECT_NE(detail.find("left camera (serial 'LEFT01'"), std::string::npos) << detail;
  EXPECT_NE(detail.find("right camera (serial 'RIGHT01'"), std::string::npos) << detail;
  // The PTU got gaze commands and answered them.
  ASSERT_TRUE(s["ptu"].is_object()) << s.dump(2);
  EXPECT_TRUE(s["ptu"]["connected"].get<bool>());
  EXPECT_GT(s["ptu"]["gaze_commands"].get<int>(), 0);
  EXPECT_GT(s["ptu"]["commands_sent"].get<int>(), 0);

  // Frames were tracked, and they carry the head's angles, which moved.
  int tracking = 0, lines = 0;
  double max_angle = 0.0;
  std::ifstream poses(out / "poses.jsonl");
  for (std::string line; std::getline(poses, line);) {
    const nlohmann::json p = nlohmann::json::parse(line);
    ++lines;
    if (p["status"] == "tracking") ++tracking;
    max_angle =
        std::max({max_angle, std::abs(p["pan"].get<double>()), std::abs(p["tilt"].get<double>())});
  }
  EXPECT_EQ(lines, s["frames_processed"].get<int>());
  EXPECT_GE(tracking, lines / 2) << "of " << lines << " frames";
  EXPECT_GT(max_angle, 0.01) << "the head never moved";

  // The recording holds what the cameras delivered, with the angles, and replays.
  hmc::drivers::ReplaySource replay(recorded);
  EXPECT_GE(replay.frame_count(), 1u);
  EXPECT_LE(replay.frame_count(), 90u);
  EXPECT_EQ(replay.calibration().left.width, 640);
  ASSERT_TRUE(replay.calibration().ptu.has_value());
  double recorded_max = 0.0;
  for (const auto& row : replay.rows()) {
    recorded_max = std::max({recorded_max, std::abs(row.pan_rad), std::abs(row.tilt_rad)});
  }
  EXPECT_GT(recorded_max, 0.0);
  hmc::StereoFrame f;
  EXPECT_TRUE(replay.next(f));
}

TEST(LiveLoop, APtuThatCannotBeOpenedIsAClearError) {
  const fs::path rig_file = work_dir() / "bad-ptu-rig.yaml";
  std::ofstream(rig_file) << hmc::model::format_stereo_calibration(
                                 hmc::model::default_stereo_calibration())
                          << "ptu: {port: /dev/nonexistent-ptu}\n";
  const ToolRun r = run_track({"--config", kConfig, "--live", "--rig", rig_file.string(), "--out",
                               (work_dir() / "out-bad").string()},
                              "bad-ptu");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("/dev/nonexistent-ptu"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--no-ptu"), std::string::npos) << r.err;
}

}  // namespace

// Runs the tests inside a private network namespace (see the file comment). Listing the
// tests (ctest's discovery) needs no namespace.
int main(int argc, char** argv) {
  if (hmc::test_support::reexec_in_netns(argc, argv)) return 1;
  testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  std::error_code ec;
  if (rc == 0) fs::remove_all(work_dir(), ec);  // kept for a look when something failed
  return rc;
}
