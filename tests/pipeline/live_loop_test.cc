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

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <string>
#include <vector>

#include "../common/netns.h"
#include "../common/synthetic_recording.h"
#include "drivers/recording/frames_csv.h"
#include "drivers/recording/replay_source.h"
#include "model/calibration.h"
#include "pipeline/eval/live_score.h"
#include "sim/fake_rig/fake_rig.h"
#include "sim/fake_rig/view.h"
#include "sim/synth/synthetic_world.h"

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
  static const fs::path dir = hmc::test_support::synthesize(
      work_dir() / "steps", "--procedural steps --frames 60 --seed 3");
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
  // A bound on a hang only: a loaded machine's fake cameras deliver a few pairs a second.
  std::string cmd = "timeout 240 " + kBin + "hmc-track";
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
  hmc::sim::warp_view(served, H, served.size(), out);
  ASSERT_EQ(out.size(), served.size());
  cv::Point peak;
  cv::Mat grey;
  cv::extractChannel(out, grey, 0);
  cv::minMaxLoc(grey, nullptr, nullptr, nullptr, &peak);
  EXPECT_NEAR(peak.x, 160 - 500 * std::tan(pan), 2.0);
  EXPECT_NEAR(peak.y, 120, 2.0);
  // No rotation: the image is served as recorded.
  hmc::sim::warp_view(served, hmc::sim::rotation_homography(K, cv::Matx33d::eye()), served.size(),
                      out);
  EXPECT_EQ(cv::norm(out, served, cv::NORM_INF), 0.0);
}

/// A one-frame recording of a person 0.8 m to the side, the head at pan `pan_rad` (hmc-synth).
fs::path still_recording(const std::string& name, double pan_rad) {
  const fs::path d = work_dir() / name;
  const fs::path config = work_dir() / (name + ".yaml");
  std::ofstream(config) << "placement: {lateral_m: 0.8}\nptu: {keyframes: [[0, " << pan_rad
                        << ", 0]]}\n";
  return hmc::test_support::synthesize(
      d, "--procedural wave --frames 1 --seed 1 --config " + config.string());
}

/// The shift, px, that aligns `b` onto `a` in the window around `centre` (phase correlation
/// of the blurred grey images, so the cameras' pixel noise does not count).
cv::Point2d misalignment(const cv::Mat& a, const cv::Mat& b, cv::Point2d centre) {
  const cv::Rect window =
      cv::Rect(cv::Point(static_cast<int>(centre.x) - 64, static_cast<int>(centre.y) - 96),
               cv::Size(128, 192)) &
      cv::Rect(0, 0, a.cols, a.rows);
  cv::Mat ga, gb;
  cv::cvtColor(a(window), ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(b(window), gb, cv::COLOR_BGR2GRAY);
  ga.convertTo(ga, CV_64F);
  gb.convertTo(gb, CV_64F);
  cv::GaussianBlur(ga, ga, cv::Size(5, 5), 1.5);
  cv::GaussianBlur(gb, gb, cv::Size(5, 5), 1.5);
  return cv::phaseCorrelate(ga, gb);
}

// The fake rig's turned view against a rendering made with the head really turned: the
// person must land where the turned cameras see them, in both cameras, so that stereo depth
// stays right while the gaze loop moves the head. The right camera sits off the pan axis and
// moves; mapped as a pure rotation it would be a pixel off (4 % of the disparity).
TEST(FakeRigView, TurnedViewMatchesARenderingAtThoseAngles) {
  const double pan = 0.3;
  const fs::path at_zero = still_recording("still0", 0.0);
  const fs::path turned = still_recording("still1", pan);
  ASSERT_FALSE(at_zero.empty() || turned.empty()) << "hmc-synth failed; see " << work_dir();
  hmc::drivers::ReplaySource a(at_zero), b(turned);
  hmc::StereoFrame fa, fb;
  ASSERT_TRUE(a.next(fa));
  ASSERT_TRUE(b.next(fb));
  ASSERT_TRUE(a.has_truth());
  Eigen::Vector3d person = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : a.truth().front().joints_W) person += p;
  person /= static_cast<double>(a.truth().front().joints_W.size());
  const hmc::model::StereoCalibration& c = a.calibration();
  const Eigen::Vector3d no_plane = Eigen::Vector3d::Constant(std::nan(""));
  for (int camera = 0; camera < 2; ++camera) {
    SCOPED_TRACE(camera);
    const cv::Mat& from = camera == 0 ? fa.left : fa.right;
    const cv::Mat& want = camera == 0 ? fb.left : fb.right;
    const hmc::model::CameraCalibration& lens = camera == 0 ? c.left : c.right;
    hmc::sim::TurnedView view(lens, lens);
    cv::Mat plane, rotation;
    view.render(from, hmc::sim::view_map(c, camera, 0.0, 0.0, pan, 0.0, person), plane);
    view.render(from, hmc::sim::view_map(c, camera, 0.0, 0.0, pan, 0.0, no_plane), rotation);
    // Where the person is in the turned view (W is the left camera at zero angles).
    cv::Vec3d rvec(0.0, -pan, 0.0);  // W -> turned camera: Ry(pan)^T
    cv::Mat R_cam_W;
    cv::Rodrigues(rvec, R_cam_W);
    Eigen::Matrix3d R_turned;
    cv::cv2eigen(R_cam_W, R_turned);
    Eigen::Isometry3d T_cam_W = Eigen::Isometry3d::Identity();
    T_cam_W.linear() = R_turned;
    if (camera == 1) T_cam_W = c.T_left_right().inverse() * T_cam_W;
    const Eigen::Vector3d p_cam = T_cam_W * person;
    const cv::Point2d centre(lens.K(0, 0) * p_cam.x() / p_cam.z() + lens.K(0, 2),
                             lens.K(1, 1) * p_cam.y() / p_cam.z() + lens.K(1, 2));
    ASSERT_TRUE(centre.inside(cv::Rect2d(0, 0, from.cols, from.rows)));
    const cv::Point2d off_plane = misalignment(want, plane, centre);
    const cv::Point2d off_rotation = misalignment(want, rotation, centre);
    std::printf(
        "camera %d: person misaligned by (%.2f, %.2f) px through its plane, (%.2f, %.2f) "
        "as a pure rotation\n",
        camera, off_plane.x, off_plane.y, off_rotation.x, off_rotation.y);
    EXPECT_LT(std::hypot(off_plane.x, off_plane.y), 0.5);
    if (camera == 1) {
      EXPECT_GT(std::abs(off_rotation.x), std::abs(off_plane.x));
    }
  }
}

// hmc-fake-rig --ptu renders the recording's world (world.yaml) at the simulator's angles
// (a real-time run: the world must render within a frame period for the two cameras to serve
// the same tick, so it is a LiveLoop test, left to Release like the others):
// the head is turned through the pty with hmc-ptu, hmc-track --live records what the GigE
// cameras delivered, and each recorded frame is exactly the world rendered through the served
// (cropped) cameras at the angles the served log gives for it, a view no recorded image holds.
TEST(LiveLoop, WorldIsRenderedAtTheSimulatorsAngles) {
  const fs::path still = still_recording("still0", 0.0);
  ASSERT_FALSE(still.empty()) << "hmc-synth failed; see " << work_dir();
  ASSERT_TRUE(fs::exists(still / hmc::sim::kWorldFileName));
  const fs::path rig_file = work_dir() / "world-rig.yaml";
  const fs::path served_log = work_dir() / "world-served.csv";
  FakeRigProcess fake({"--recording", still.string(), "--ptu", "--crop", "320x240", "--write-rig",
                       rig_file.string(), "--served-log", served_log.string(), "--ptu-link",
                       (work_dir() / "world-ttyPTU").string(), "--duration", "280"});
  ASSERT_TRUE(fake.started());
  const std::string ptu_port = fake.wait_for_line("ptu: ");
  ASSERT_FALSE(ptu_port.empty()) << "see " << work_dir() / "fake-rig.err";
  ASSERT_EQ(fake.wait_for_line("rig: "), rig_file.string());
  const double pan = 0.3, tilt = -0.05;
  const std::string goto_cmd = "timeout 30 " + kBin + "hmc-ptu --port " + ptu_port + " goto " +
                               std::to_string(pan) + " " + std::to_string(tilt) + " > " +
                               (work_dir() / "world-goto.out").string() + " 2>&1";
  ASSERT_EQ(std::system(goto_cmd.c_str()), 0) << "see " << work_dir() / "world-goto.out";
  const fs::path recorded = work_dir() / "world-recorded";
  const ToolRun r = run_track(
      {"--config", kConfig, "--live", "--rig", rig_file.string(), "--no-ptu", "--out",
       (work_dir() / "world-out").string(), "--max-frames", "4", "--record", recorded.string()},
      "world-track");
  EXPECT_EQ(fake.stop(), 0);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // The head stood still at the commanded angles (to the unit's resolution) while recording.
  const std::vector<hmc::pipeline::ServedFill> fills = hmc::pipeline::read_served_log(served_log);
  ASSERT_FALSE(fills.empty());
  const hmc::pipeline::ServedFill& last = fills.back();
  EXPECT_NEAR(last.pan_rad, pan, 1e-3);
  EXPECT_NEAR(last.tilt_rad, tilt, 1e-3);

  const hmc::model::StereoCalibration served = hmc::model::load_stereo_calibration(rig_file);
  ASSERT_EQ(served.left.width, 320);
  hmc::sim::SyntheticWorld world(hmc::sim::load_world(still), served,
                                 fs::path(HMC_SOURCE_DIR) / "config" / "skeletons");
  hmc::sim::StereoImages want;
  world.render(0, 0.0, last.pan_rad, last.tilt_rad, want);  // the one-frame recording's frame
  hmc::drivers::ReplaySource replay(recorded);
  hmc::StereoFrame f;
  int frames = 0;
  while (replay.next(f)) {
    ASSERT_EQ(f.left.size(), want.left.size());
    EXPECT_EQ(cv::norm(f.left, want.left, cv::NORM_INF), 0.0) << "left, frame " << frames;
    EXPECT_EQ(cv::norm(f.right, want.right, cv::NORM_INF), 0.0) << "right, frame " << frames;
    ++frames;
  }
  EXPECT_GE(frames, 2);
  // The turned view is not the recorded one: the person moved across the image.
  hmc::sim::StereoImages at_zero;
  world.render(0, 0.0, 0.0, 0.0, at_zero);
  EXPECT_GT(cv::norm(at_zero.left, want.left, cv::NORM_L1) / want.left.total(), 5.0);
}

TEST(LiveLoop, TracksSteersTheSimulatedHeadAndRecords) {
  ASSERT_FALSE(recording().empty()) << "hmc-synth failed; see " << work_dir() / "steps.log";
  const fs::path rig_file = work_dir() / "rig.yaml";
  FakeRigProcess fake({"--recording", recording().string(), "--ptu", "--write-rig",
                       rig_file.string(), "--duration", "280"});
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
  // Every frame is processed or dropped by the real-time gate (how many depends on the
  // machine's speed); enough are processed to lock on and steer.
  EXPECT_EQ(s["frames_processed"].get<int>() + s["frames_dropped"].get<int>() +
                s["frames_failed"].get<int>(),
            90);
  EXPECT_GE(s["frames_processed"].get<int>(), 10);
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

fs::path crossing_dir() {
  return fs::path(::testing::TempDir()) / "hmc_live_loop_data" / "crossing240";
}

/// A person walking sideways +-1 m across the room and back (hmc-synth "crossing", 8 s), shared
/// by the test processes ctest runs (synthesize() writes it once, atomically).
const fs::path& crossing_recording() {
  static const fs::path dir =
      hmc::test_support::synthesize(crossing_dir(), "--procedural crossing --frames 240 --seed 5");
  return dir;
}

struct LiveRun {
  ToolRun track;
  fs::path rig;
  fs::path served_log;
  fs::path out;
  int fake_rig_exit = -1;
};

/// hmc-fake-rig serving `recording` (with `fake_args`) and hmc-track --live on it for
/// `frames` frames (with `track_args`).
LiveRun run_live(const std::string& name, const fs::path& recording,
                 const std::vector<std::string>& fake_args,
                 const std::vector<std::string>& track_args, int frames) {
  LiveRun run;
  run.rig = work_dir() / (name + "-rig.yaml");
  run.served_log = work_dir() / (name + "-served.csv");
  run.out = work_dir() / (name + "-out");
  std::vector<std::string> args{"--recording",  recording.string(),
                                "--write-rig",  run.rig.string(),
                                "--served-log", run.served_log.string(),
                                "--duration",   "280",
                                "--ptu-link",   (work_dir() / (name + "-ttyPTU")).string()};
  args.insert(args.end(), fake_args.begin(), fake_args.end());
  FakeRigProcess fake(args);
  if (!fake.started() || fake.wait_for_line("rig: ") != run.rig.string()) return run;
  std::vector<std::string> track{"--config",       kConfig,          "--live",
                                 "--rig",          run.rig.string(), "--out",
                                 run.out.string(), "--max-frames",   std::to_string(frames)};
  track.insert(track.end(), track_args.begin(), track_args.end());
  run.track = run_track(track, name);
  run.fake_rig_exit = fake.stop();
  return run;
}

hmc::pipeline::LiveScore score(const LiveRun& run, const fs::path& recording) {
  return hmc::pipeline::score_live_run(recording, run.served_log, run.out / "poses.jsonl",
                                       hmc::model::load_stereo_calibration(run.rig));
}

/// `recording` restricted to its rows `frames` (of frames.csv), sharing its images and truth:
/// the frames a live run processed, for a replay that sees exactly those.
fs::path subset_recording(const fs::path& recording, std::vector<std::size_t> frames,
                          const std::string& name) {
  const fs::path dir = work_dir() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* file : {"rig.yaml", "truth.csv", "meta.yaml", "world.yaml"}) {
    if (fs::exists(recording / file)) fs::copy_file(recording / file, dir / file);
  }
  for (const char* images : {"left", "right"}) {
    fs::create_directory_symlink(fs::absolute(recording / images), dir / images);
  }
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  const hmc::drivers::ReplaySource whole(recording);
  std::ofstream csv(dir / "frames.csv");
  csv << hmc::drivers::kFramesCsvHeader << "\n";
  char pan[32], tilt[32];
  for (const std::size_t k : frames) {
    const hmc::drivers::FrameRow& r = whole.rows().at(k);
    std::snprintf(pan, sizeof pan, "%.17g", r.pan_rad);
    std::snprintf(tilt, sizeof tilt, "%.17g", r.tilt_rad);
    csv << r.seq << "," << r.t_left_ns << "," << r.t_right_ns << "," << pan << "," << tilt << ","
        << r.left << "," << r.right << "\n";
  }
  return dir;
}

// Issue 8's end-to-end figure: the live path (fake GigE cameras, the driver's pairing and
// clock mapping, the real-time gate) tracks a recording about as well as its replay does.
// Which frames the live run gets to process depends on the machine's speed (the gate drops
// the rest), and a filter that sees a third of the frames tracks worse, so the reference is a
// replay of exactly the frames the live run processed: what is left is what the live path
// itself adds or loses.
TEST(LiveLoop, LiveTrackingIsAsAccurateAsTheReplayOfTheSameFrames) {
  const fs::path& rec = crossing_recording();
  ASSERT_FALSE(rec.empty()) << "hmc-synth failed; see " << crossing_dir().string() << ".log";
  const int frames =
      200;  // fewer than the recording's 240, so the served loop wraps only under load
  const LiveRun live = run_live("live", rec, {}, {}, frames);
  ASSERT_EQ(live.track.exit_code, 0) << live.track.err;
  EXPECT_EQ(live.fake_rig_exit, 0);
  EXPECT_NE(live.track.out.find("left camera"), std::string::npos) << live.track.out;
  std::ifstream live_summary_in(live.out / "summary.json");
  const nlohmann::json live_summary = nlohmann::json::parse(live_summary_in);
  const hmc::pipeline::LiveScore s = score(live, rec);

  const fs::path same = subset_recording(rec, s.frames, "live-frames");
  const ToolRun replay = run_track({"--config", kConfig, "--replay", same.string(), "--out",
                                    (work_dir() / "replay-out").string()},
                                   "replay");
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  std::ifstream summary_in(work_dir() / "replay-out" / "summary.json");
  const nlohmann::json replay_summary = nlohmann::json::parse(summary_in);
  const double replay_rms = replay_summary["rms"]["mean_m"].get<double>();
  std::printf(
      "live: %lld poses of %d frames, %lld matched, %lld tracking, RMS %.1f cm; replay of "
      "those %d frames RMS %.1f cm\n",
      static_cast<long long>(s.poses), frames, static_cast<long long>(s.matched),
      static_cast<long long>(s.tracking), 100.0 * s.rms.mean_rms_m,
      replay_summary["frames_processed"].get<int>(), 100.0 * replay_rms);
  RecordProperty("live_rms_mm", static_cast<int>(1000.0 * s.rms.mean_rms_m));
  RecordProperty("replay_rms_mm", static_cast<int>(1000.0 * replay_rms));
  EXPECT_EQ(live_summary["frames_in"], frames);
  EXPECT_EQ(s.poses, live_summary["frames_processed"].get<int>());
  EXPECT_GE(s.poses, 20);             // enough to lock on and be scored
  EXPECT_GE(s.matched, s.poses - 2);  // every pose is a frame the rig served
  // One replayed pose per distinct frame. Two live poses can show the same recording frame:
  // ticks the driver could not pair still advance the served loop, which then wraps on a
  // loaded machine.
  const std::set<std::size_t> distinct(s.frames.begin(), s.frames.end());
  EXPECT_EQ(replay_summary["frames_processed"].get<int64_t>(),
            static_cast<int64_t>(distinct.size()));
  EXPECT_GE(s.tracking, s.poses * 3 / 4);
  EXPECT_GT(s.rms.frames, 0);
  EXPECT_LE(s.rms.mean_rms_m, 1.5 * replay_rms + 0.03);
}

// Issue 9's closed loop on images: the rig serves a view too narrow to keep a person who walks
// +-1 m across the room (a 320x240 window of the 640x480 recording, 32 degrees wide); the
// tracker, the gaze loop and the simulated PTU keep the head in the image, and without the
// loop (--no-ptu: the head stays put) the person leaves it.
TEST(LiveLoop, GazeLoopKeepsAPersonWalkingAcrossInView) {
  const fs::path& rec = crossing_recording();
  ASSERT_FALSE(rec.empty()) << "hmc-synth failed; see " << crossing_dir().string() << ".log";
  const int frames = 230;
  // The world at 10 frames a second (a third of the recorded walking speed): the loop's
  // bandwidth is the tracker's frame rate, and a loaded machine tracks a third of the
  // frames the rig serves at 30 Hz; the person then walks out of view before the head turns.
  const std::vector<std::string> narrow{"--ptu", "--crop", "320x240", "--fps", "10"};
  const LiveRun on = run_live("gaze-on", rec, narrow, {}, frames);
  ASSERT_EQ(on.track.exit_code, 0) << on.track.err;
  const LiveRun off = run_live("gaze-off", rec, narrow, {"--no-ptu"}, frames);
  ASSERT_EQ(off.track.exit_code, 0) << off.track.err;
  const hmc::pipeline::LiveScore with_loop = score(on, rec);
  const hmc::pipeline::LiveScore without = score(off, rec);
  const auto& head = with_loop.rms.joints[0];  // model::kJointNames[0]
  std::printf(
      "head in the image: %.1f %% of %lld frames with the gaze loop, %.1f %% of %lld "
      "without; with the loop RMS %.1f cm (head %.1f cm) over %lld frames\n",
      100.0 * with_loop.in_view_fraction(), static_cast<long long>(with_loop.fills),
      100.0 * without.in_view_fraction(), static_cast<long long>(without.fills),
      100.0 * with_loop.rms.mean_rms_m, 100.0 * head.rms_m,
      static_cast<long long>(with_loop.rms.frames));
  RecordProperty("in_view_with_loop_permille",
                 static_cast<int>(1000.0 * with_loop.in_view_fraction()));
  RecordProperty("in_view_without_permille", static_cast<int>(1000.0 * without.in_view_fraction()));
  EXPECT_GE(with_loop.fills, frames - 10);
  EXPECT_GE(with_loop.in_view_fraction(), 0.95);
  EXPECT_LT(without.in_view_fraction(), 0.75);  // the scenario does leave a fixed view
  // Two thirds: at 10 Hz the lock takes as many frames but each is a third of the walk
  // (72 % tracking beside stress-ng, with the head 2.3 cm off).
  EXPECT_GE(with_loop.tracking, with_loop.poses * 2 / 3);
  EXPECT_LT(head.rms_m, 0.10);                // the head the loop steers by stays tracked
  EXPECT_LT(with_loop.rms.mean_rms_m, 0.45);  // and the body does not run away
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
