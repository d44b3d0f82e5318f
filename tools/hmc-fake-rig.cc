// hmc-fake-rig: serves a recording (or a test pattern) as two GigE Vision cameras through
// Aravis' fake camera, so the live path runs with no hardware. Run it, and the program that
// connects to it, inside one private network namespace:
//
//   tools/run-in-netns.sh sh -c 'hmc-fake-rig --recording rec --write-rig /tmp/rig.yaml &
//                                 sleep 1; hmc-track --live --rig /tmp/rig.yaml ...'
//
// With --ptu the rig is a head on a pan-tilt unit: a PTU-D46 simulator runs in this process on
// a pseudo-terminal (its path is printed, kept at a stable symlink --ptu-link, and written as
// ptu.port into --write-rig), and every frame is sent as the head sees it at the simulated
// angles of the moment. How (--view):
//   world (the default for a recording hmc-synth made, which holds world.yaml): the recording's
//     synthetic world is rendered again, each stereo pair once, at the angles when its first
//     fill comes and at the recording frame's time, through the served cameras (a crop of the
//     recorded ones with --crop). The head sees the rest of the room as it turns, and the
//     person from its new viewpoint; at the recorded angles the frame is the recording's own.
//   warp (any other recording): the recording's image is warped by the rotation from the
//     angles it was recorded at (frames.csv pan/tilt) to the simulator's current ones
//     (sim/fake_rig/view.h): a rotation of the rays for a camera on the rotation axes, through
//     the mount of rig.yaml `ptu` (or the camera on the axes when the recording has none,
//     which --write-rig then writes); for a camera off the axes (the right one) through the
//     plane at the person's depth (truth.csv of a synthetic recording; a pure rotation without
//     truth), lens distortion undone and redone. What was outside the recorded view is black.
// --crop WxH serves the central WxH window of the recording (same pixel scale, a narrower
// field of view), so a head that turns finds the person in the rest of a wider recording.
//
// --served-log FILE writes one CSV line per fill, what each camera sent and when:
//   t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad
// (host monotonic time of the fill, 0 left / 1 right, fills since streaming started, the
// recording frame served, the frame's device timestamp, the head's angles in that view), so a
// live run can be scored against the recording's ground truth (hmc-eval --live-run).
//
// Imperfect cameras: --left-clock-offset-ns, --left-drift-ppm, --left-jitter-ns, --left-drop
// (and the --right-... ones) give a camera its own clock (offset, drift, timestamp jitter) and
// make it skip ticks; --loss loses packets. --check-pairs N then receives N pairs through the
// live driver in this process and prints how they fared: pairs of mismatched ticks, damaged
// frames delivered, dropped and incomplete frames, and the clock mapping's error against the
// rig's true tick times (run it with a --pattern, whose frames are all distinct).
//
// Stops on SIGINT or SIGTERM, or after --duration seconds.
#include <fmt/format.h>
#include <glib-unix.h>
#include <glib.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "cli.h"
#include "core/clock.h"
#include "core/data_dir.h"
#include "core/logging.h"
#include "drivers/aravis/aravis_stereo.h"
#include "drivers/recording/replay_source.h"
#include "drivers/recording/truth_csv.h"
#include "model/calibration.h"
#include "sim/fake_rig/fake_rig.h"
#include "sim/fake_rig/pair_check.h"
#include "sim/fake_rig/view.h"
#include "sim/ptu/ptu_simulator.h"
#include "sim/synth/synthetic_world.h"

namespace {

struct Loaded {
  hmc::sim::ServedFrames frames;
  hmc::model::StereoCalibration calibration;
  std::vector<std::pair<double, double>> pan_tilt;  ///< recorded angles per frame, rad
  std::vector<int64_t> t_ns;                        ///< recorded (left) frame times, ns
  /// Per frame, the mean of the true joints in W (the plane views are mapped through), m;
  /// NaN where the recording has no truth.
  std::vector<Eigen::Vector3d> person_W;
};

/// Reads a recording; with `images` false only its index (frames.csv, rig.yaml, truth.csv),
/// and every frame is then one black image of the recording's size (the world view renders
/// what is sent, so nothing is decoded).
Loaded load_recording(const std::string& dir, int max_frames, bool images) {
  hmc::drivers::ReplayConfig replay;
  replay.max_frames = max_frames;
  hmc::drivers::ReplaySource source(dir, replay);
  Loaded out;
  out.calibration = source.calibration();
  const auto person_at = [&](uint64_t seq) {
    Eigen::Vector3d mean = Eigen::Vector3d::Constant(std::nan(""));
    const std::ptrdiff_t row = hmc::drivers::find_truth(source.truth(), seq);
    if (row < 0) return mean;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const Eigen::Vector3d& p : source.truth()[static_cast<std::size_t>(row)].joints_W) {
      if (p.allFinite()) {
        sum += p;
        ++n;
      }
    }
    if (n > 0) mean = sum / n;
    return mean;
  };
  if (images) {
    hmc::StereoFrame frame;
    while (source.next(frame)) {
      out.frames.left.push_back(frame.left.clone());
      out.frames.right.push_back(frame.right.clone());
      out.pan_tilt.emplace_back(frame.pan_rad, frame.tilt_rad);
      out.t_ns.push_back(frame.t_left_ns);
      out.person_W.push_back(person_at(frame.seq));
    }
  } else {
    const auto& rows = source.rows();
    const std::size_t n =
        max_frames > 0 ? std::min(rows.size(), static_cast<std::size_t>(max_frames)) : rows.size();
    // Copies of one Mat share its pixels.
    const cv::Mat black =
        cv::Mat::zeros(out.calibration.left.height, out.calibration.left.width, CV_8UC3);
    for (std::size_t i = 0; i < n; ++i) {
      out.frames.left.push_back(black);
      out.frames.right.push_back(black);
      out.pan_tilt.emplace_back(rows[i].pan_rad, rows[i].tilt_rad);
      out.t_ns.push_back(rows[i].t_left_ns);
      out.person_W.push_back(person_at(rows[i].seq));
    }
  }
  if (out.frames.left.empty()) throw std::runtime_error("recording " + dir + " has no frames");
  return out;
}

// A live rig.yaml naming the fake cameras beside the calibration (DESIGN.md).
void write_rig(const std::string& file, const hmc::model::StereoCalibration& calibration,
               const hmc::sim::FakeRigConfig& fake, const std::string& sync_mode,
               const std::string& pixel_format, const std::string& ptu_port) {
  YAML::Node root = YAML::Load(hmc::model::format_stereo_calibration(calibration));
  root["left"]["source"]["kind"] = "gige";
  root["left"]["source"]["serial"] = fake.left_serial;
  root["left"]["source"]["address"] = fake.left_address;
  root["right"]["source"]["kind"] = "gige";
  root["right"]["source"]["serial"] = fake.right_serial;
  root["right"]["source"]["address"] = fake.right_address;
  if (!pixel_format.empty()) {
    root["left"]["source"]["pixel_format"] = pixel_format;
    root["right"]["source"]["pixel_format"] = pixel_format;
  }
  root["sync"]["mode"] = sync_mode;
  root["sync"]["frame_rate_hz"] = fake.frame_rate_hz;
  root["sync"]["tolerance_ms"] = 12.0;
  if (!ptu_port.empty()) {
    root["ptu"]["port"] = ptu_port;
    root["ptu"]["poll_period_ms"] = 20;
  }
  YAML::Emitter emitter;
  emitter << root;
  std::ofstream out(file);
  out << emitter.c_str() << "\n";
  if (!out) throw std::runtime_error("cannot write " + file);
}

/// --check-pairs: receives `pairs` pairs from `rig` through AravisStereo (RGB8, timestamp
/// pairing on the host clock) and prints the figures. Returns the exit code: 0, or 3 when a
/// pair had mismatched ticks or a damaged frame, or fewer pairs came than asked.
int check_pairs(const hmc::sim::FakeRig& rig, const hmc::model::StereoCalibration& calibration,
                int pairs) {
  const hmc::sim::FakeRigConfig& fake = rig.config();
  hmc::drivers::AravisRigConfig config;
  config.left.address = fake.left_address;
  config.left.pixel_format = "RGB8";
  // Aravis' fake camera does not resend, so a request would only hold an incomplete frame.
  config.left.resend = hmc::drivers::ResendPolicy::kNever;
  hmc::drivers::CameraSourceConfig right = config.left;
  right.address = fake.right_address;
  config.right = right;
  config.sync.mode = hmc::drivers::SyncMode::kTimestamp;
  config.sync.frame_rate_hz = fake.frame_rate_hz;
  hmc::drivers::AravisStereo stereo(calibration, config);
  hmc::sim::PairChecker check(rig);

  // Ends a capture that stops delivering (a driver that pairs nothing) with the figures so far.
  const auto bound = std::chrono::duration<double>(30.0 + 4.0 * pairs / fake.frame_rate_hz);
  std::mutex mutex;
  std::condition_variable done_cv;
  bool done = false;
  std::thread watchdog([&] {
    std::unique_lock<std::mutex> lock(mutex);
    if (!done_cv.wait_for(lock, bound, [&] { return done; })) stereo.stop();
  });
  const int64_t start = hmc::monotonic_now_ns();
  const uint64_t served_before = rig.pairs_served();
  hmc::StereoFrame frame;
  while (check.figures().pairs < static_cast<uint64_t>(pairs) && stereo.next(frame)) {
    check.add(frame);
  }
  const double seconds = static_cast<double>(hmc::monotonic_now_ns() - start) * 1e-9;
  const uint64_t served = rig.pairs_served() - served_before;
  {
    std::lock_guard<std::mutex> lock(mutex);
    done = true;
  }
  done_cv.notify_all();
  watchdog.join();

  const hmc::sim::PairCheckFigures& f = check.figures();
  const hmc::drivers::CameraHealth l = stereo.health(0);
  const hmc::drivers::CameraHealth r = stereo.health(1);
  const auto faults = [](const hmc::sim::FakeCameraFaults& c) {
    return fmt::format("offset {:+.3f} s, drift {:+.0f} ppm, jitter {:.0f} us, drop {:.1f} %",
                       c.clock_offset_ns * 1e-9, c.clock_drift_ppm, c.timestamp_jitter_ns * 1e-3,
                       c.drop_probability * 100.0);
  };
  std::printf(
      "check-pairs: %llu pairs in %.1f s (ticks both cameras sent: %llu), packet loss %.2f %%\n"
      "  left  %s\n  right %s\n"
      "  pairs with mismatched frames: %llu\n"
      "  pairs with a damaged frame: %llu\n"
      "  timestamps: %llu not increasing, %llu spaced off whole periods by > %.1f ms\n"
      "  clock mapping error vs true tick times: mean %+.1f us, mean |e| %.1f us, max |e| "
      "%.1f us (%llu stamps); |t_left - t_right| max %.1f us\n"
      "  dropped by the rig (never sent): left %llu, right %llu\n"
      "  driver: missing frames left %llu, right %llu; incomplete left %llu, right %llu; "
      "dropped unpaired left %llu, right %llu\n",
      static_cast<unsigned long long>(f.pairs), seconds, static_cast<unsigned long long>(served),
      fake.packet_loss * 100.0, faults(fake.left_faults).c_str(), faults(fake.right_faults).c_str(),
      static_cast<unsigned long long>(f.mismatched), static_cast<unsigned long long>(f.damaged),
      static_cast<unsigned long long>(f.non_monotonic),
      static_cast<unsigned long long>(f.bad_spacing), 3.0, f.error_mean_us, f.error_mean_abs_us,
      f.error_max_abs_us, static_cast<unsigned long long>(f.scored), f.left_right_max_abs_us,
      static_cast<unsigned long long>(rig.frames_dropped(0)),
      static_cast<unsigned long long>(rig.frames_dropped(1)),
      static_cast<unsigned long long>(l.stats.missing_frames),
      static_cast<unsigned long long>(r.stats.missing_frames),
      static_cast<unsigned long long>(l.stats.incomplete),
      static_cast<unsigned long long>(r.stats.incomplete),
      static_cast<unsigned long long>(l.dropped), static_cast<unsigned long long>(r.dropped));
  std::fflush(stdout);
  if (f.pairs < static_cast<uint64_t>(pairs)) {
    spdlog::error("--check-pairs: only {} of {} pairs came in {:.0f} s", f.pairs, pairs,
                  bound.count());
    return 3;
  }
  return f.mismatched == 0 && f.damaged == 0 ? 0 : 3;
}

/// The served-log CSV (see the file comment); both cameras' threads write to it.
class ServedLog {
 public:
  explicit ServedLog(const std::string& file) : file_(std::fopen(file.c_str(), "w")) {
    if (file_ == nullptr) throw std::runtime_error("cannot write the served log " + file);
    std::fprintf(file_, "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n");
  }
  ~ServedLog() { std::fclose(file_); }
  ServedLog(const ServedLog&) = delete;
  ServedLog& operator=(const ServedLog&) = delete;
  void write(const hmc::sim::FillInfo& fill, double pan_rad, double tilt_rad) {
    const int64_t now = hmc::monotonic_now_ns();
    std::lock_guard<std::mutex> lock(mutex_);
    std::fprintf(file_, "%lld,%d,%llu,%zu,%lld,%.9g,%.9g\n", static_cast<long long>(now),
                 fill.camera, static_cast<unsigned long long>(fill.frame), fill.index,
                 static_cast<long long>(fill.t_device_ns), pan_rad, tilt_rad);
    std::fflush(file_);  // a run that is killed still leaves what it served
  }

 private:
  std::mutex mutex_;
  std::FILE* file_;
};

/// The world view (see the file comment): each stereo pair is rendered once, by whichever
/// camera's fill for it comes first, at the angles of that moment; the other camera's fill
/// gets its side of the same pair. The last two pairs are kept, so a camera that lags its twin
/// by a frame still gets its side. Both cameras' streaming threads call fill().
class WorldPairs {
 public:
  /// `frame_rate_hz`: the cameras' rate, against which slow renders are reported;
  /// `skeletons_dir`: the shared data's skeleton maps.
  WorldPairs(const hmc::sim::WorldConfig& world, const hmc::model::StereoCalibration& serve,
             std::vector<int64_t> t_ns, double frame_rate_hz,
             const std::filesystem::path& skeletons_dir)
      : world_(world, serve, skeletons_dir),
        t_ns_(std::move(t_ns)),
        period_ns_(static_cast<int64_t>(1e9 / frame_rate_hz)) {}

  /// Writes camera `fill.camera`'s side of the fill's pair into `out`; `pan_rad`/`tilt_rad`
  /// are the angles now, and become the angles the pair was rendered at.
  void fill(const hmc::sim::FillInfo& fill, double& pan_rad, double& tilt_rad, cv::Mat& out) {
    std::lock_guard<std::mutex> lock(mutex_);
    Pair* pair = nullptr;
    for (Pair& p : pairs_) {
      if (p.valid && p.frame == fill.frame) pair = &p;
    }
    if (pair == nullptr) {
      pair = &pairs_[next_];
      next_ = 1 - next_;
      const double t_s =
          fill.index < t_ns_.size() ? 1e-9 * static_cast<double>(t_ns_[fill.index]) : 0.0;
      const int64_t start = hmc::monotonic_now_ns();
      world_.render(fill.index, t_s, pan_rad, tilt_rad, pair->images);
      const int64_t took = hmc::monotonic_now_ns() - start;
      // A pair that takes most of a period makes the cameras miss ticks, and two cameras
      // that serve different ticks cannot be paired: say so instead of going quiet.
      if (10 * took > 8 * period_ns_ && slow_renders_++ % 100 == 0) {
        spdlog::warn(
            "world view: a stereo pair took {:.1f} ms to render, most of the {:.1f} ms frame "
            "period ({} such pairs so far); the cameras will skip frames. Serve a smaller view "
            "(--crop), a lower --fps, or a plainer scene",
            1e-6 * static_cast<double>(took), 1e-6 * static_cast<double>(period_ns_),
            slow_renders_);
      }
      pair->frame = fill.frame;
      pair->pan_rad = pan_rad;
      pair->tilt_rad = tilt_rad;
      pair->valid = true;
    }
    pan_rad = pair->pan_rad;
    tilt_rad = pair->tilt_rad;
    (fill.camera == 0 ? pair->images.left : pair->images.right).copyTo(out);
  }

 private:
  struct Pair {
    hmc::sim::StereoImages images;
    uint64_t frame = 0;
    double pan_rad = 0.0, tilt_rad = 0.0;
    bool valid = false;
  };
  std::mutex mutex_;
  hmc::sim::SyntheticWorld world_;
  std::vector<int64_t> t_ns_;
  std::array<Pair, 2> pairs_;
  int next_ = 0;
  int64_t period_ns_;
  uint64_t slow_renders_ = 0;
};

/// Renders each fill as the head sees it (see the file comment): at the simulator's current
/// angles when there is one (`unit`), else at the recorded ones, through the served cameras'
/// intrinsics (`serve`, a crop of the recording's): from the world when `world` is given, else
/// by warping the recorded frame; logs each fill when `log` is given.
hmc::sim::FrameRenderer view_renderer(const Loaded& loaded,
                                      const hmc::model::StereoCalibration& serve,
                                      hmc::sim::PtuSimulator* unit,
                                      std::shared_ptr<WorldPairs> world, ServedLog* log) {
  const hmc::model::StereoCalibration& c = loaded.calibration;
  const cv::Size size(serve.left.width, serve.left.height);
  const bool same_view = unit == nullptr && size == cv::Size(c.left.width, c.left.height);
  // One per camera: each is used only by its camera's streaming thread.
  auto views =
      std::make_shared<std::array<hmc::sim::TurnedView, 2>>(std::array<hmc::sim::TurnedView, 2>{
          hmc::sim::TurnedView(c.left, serve.left), hmc::sim::TurnedView(c.right, serve.right)});
  const std::vector<std::pair<double, double>> recorded = loaded.pan_tilt;
  const std::vector<Eigen::Vector3d> person_W = loaded.person_W;
  return [=](const hmc::sim::FillInfo& fill, const cv::Mat& served, cv::Mat& out) {
    const auto [pan0, tilt0] =
        fill.index < recorded.size() ? recorded[fill.index] : std::pair{0.0, 0.0};
    double pan = pan0, tilt = tilt0;
    if (unit != nullptr) {
      const hmc::sim::SimAngles now = unit->angles();
      pan = now.pan_rad;
      tilt = now.tilt_rad;
    }
    if (world) {
      world->fill(fill, pan, tilt, out);
      if (log != nullptr) log->write(fill, pan, tilt);
      return true;
    }
    if (log != nullptr) log->write(fill, pan, tilt);
    if (same_view) return false;
    const Eigen::Vector3d person = fill.index < person_W.size()
                                       ? person_W[fill.index]
                                       : Eigen::Vector3d::Constant(std::nan(""));
    (*views)[fill.camera].render(
        served, hmc::sim::view_map(c, fill.camera, pan0, tilt0, pan, tilt, person), out);
    return true;
  };
}

gboolean quit(gpointer loop) {
  g_main_loop_quit(static_cast<GMainLoop*>(loop));
  return G_SOURCE_REMOVE;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Serves a recording as two fake GigE Vision cameras (Aravis fake camera)"};
  std::string recording;
  std::string pattern;
  int max_frames = 300;
  std::string write_rig_file;
  std::string sync_mode = "timestamp";
  std::string pixel_format = "RGB8";
  double duration_s = 0.0;
  bool with_ptu = false;
  std::string ptu_link;
  std::string crop;
  std::string served_log_file;
  std::string view = "auto";
  int check_pair_count = 0;
  hmc::sim::FakeRigConfig fake;
  auto* source = app.add_option("--recording", recording, "recording directory to serve");
  app.add_option("--pattern", pattern, "serve a generated test pattern of WxH instead")
      ->excludes(source);
  app.add_option("--frames", max_frames, "frames to load and serve in a loop")
      ->check(hmc::cli::integer(1));
  app.add_option("--fps", fake.frame_rate_hz, "free-run frame rate until the driver sets one")
      ->check(hmc::cli::number(0.1, 1000.0));
  app.add_option("--loss", fake.packet_loss, "fraction of GVSP packets to drop")
      ->check(hmc::cli::number(0.0, 1.0));
  for (auto [side, faults] :
       {std::pair{"left", &fake.left_faults}, std::pair{"right", &fake.right_faults}}) {
    const std::string s = side;
    app.add_option("--" + s + "-clock-offset-ns", faults->clock_offset_ns,
                   "the " + s + " camera's clock minus the host real-time clock, ns (default 0)")
        ->check(hmc::cli::integer(-1'000'000'000'000'000, 1'000'000'000'000'000));
    app.add_option("--" + s + "-drift-ppm", faults->clock_drift_ppm,
                   "rate error of the " + s + " camera's clock, ppm, within +-1000 (default 0)")
        ->check(hmc::cli::number(-1000.0, 1000.0));
    app.add_option("--" + s + "-jitter-ns", faults->timestamp_jitter_ns,
                   "standard deviation of the " + s + " camera's timestamp error, ns (default 0)")
        ->check(hmc::cli::number(0.0, 1e7));
    app.add_option("--" + s + "-drop", faults->drop_probability,
                   "fraction of ticks the " + s + " camera sends nothing for (default 0)")
        ->check(hmc::cli::number(0.0, 1.0));
  }
  app.add_option("--faults-seed", fake.faults_seed,
                 "seed of the cameras' timestamp jitter and dropped ticks (default 1)")
      ->check(hmc::cli::integer(0));
  app.add_option("--check-pairs", check_pair_count,
                 "receive this many pairs through the live driver, print how they fared "
                 "(mismatched, damaged, dropped, incomplete, clock-mapping error) and exit")
      ->check(hmc::cli::integer(1, 1'000'000));
  app.add_option("--left-address", fake.left_address,
                 "IPv4 address the left camera answers on (default " + fake.left_address + ")");
  app.add_option("--right-address", fake.right_address,
                 "IPv4 address the right camera answers on (default " + fake.right_address + ")");
  app.add_option("--left-serial", fake.left_serial,
                 "serial number of the left camera, written to --write-rig (default " +
                     fake.left_serial + ")");
  app.add_option("--right-serial", fake.right_serial,
                 "serial number of the right camera, written to --write-rig (default " +
                     fake.right_serial + ")");
  app.add_option("--write-rig", write_rig_file,
                 "write a live rig.yaml (calibration + these cameras) for hmc-track --live");
  app.add_option("--sync", sync_mode, "sync.mode written to --write-rig")
      ->check(CLI::IsMember({"timestamp", "software_trigger"}));
  app.add_option("--pixel-format", pixel_format, "pixel format written to --write-rig");
  app.add_option("--duration", duration_s, "stop after this many seconds (0: until a signal)")
      ->check(hmc::cli::number(0.0, 1e6));
  app.add_flag("--ptu", with_ptu,
               "simulate a PTU-D46 on a pty and serve the view at its current pan/tilt");
  app.add_option("--ptu-link", ptu_link,
                 "stable symlink to the PTU pty (default: ttyPTU beside --write-rig, else "
                 "/tmp/hmc-fake-rig-<pid>.ptu)");
  app.add_option("--crop", crop,
                 "serve the central WxH window of the recording (a narrower view; with --ptu "
                 "the head finds the rest of the recording as it turns)");
  app.add_option("--view", view,
                 "how a turned or cropped view is made: world (render the recording's "
                 "world.yaml), warp (warp the recorded image), auto (world when there is one)")
      ->check(CLI::IsMember({"auto", "world", "warp"}));
  app.add_option("--served-log", served_log_file,
                 "write a CSV line per fill: time, camera, recording frame, head angles");
  hmc::cli::exit_codes(app,
                       {{0, "stopped by SIGINT, SIGTERM or --duration; --check-pairs: all held"},
                        {1,
                         "failure (a recording that cannot be read, cameras that cannot "
                         "be served)"},
                        {2, "bad command line"},
                        {3,
                         "--check-pairs: a pair of mismatched frames, a damaged frame "
                         "delivered, or fewer pairs than asked"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;

  hmc::LogConfig log_config;
  hmc::LoggingSession logging(log_config, "hmc-fake-rig");
  try {
    Loaded loaded;
    std::optional<hmc::sim::WorldConfig> world_config;
    const bool new_view = with_ptu || !crop.empty();
    if (!recording.empty()) {
      const bool has_world =
          std::filesystem::exists(std::filesystem::path(recording) / hmc::sim::kWorldFileName);
      if (view == "world" && !has_world) {
        throw std::runtime_error("--view world: " + recording + " has no " +
                                 hmc::sim::kWorldFileName +
                                 " (recordings hmc-synth makes have one); use --view warp");
      }
      if (view == "world" || (view == "auto" && has_world && new_view)) {
        world_config = hmc::sim::load_world(recording);
      }
      loaded = load_recording(recording, max_frames, !world_config);
    } else {
      if (view == "world") throw std::runtime_error("--view world needs a --recording");
      int width = 640, height = 480;
      if (!pattern.empty() && (std::sscanf(pattern.c_str(), "%dx%d", &width, &height) != 2 ||
                               width <= 0 || height <= 0)) {
        throw std::runtime_error("--pattern wants a positive WxH, e.g. 640x480, not '" + pattern +
                                 "'");
      }
      loaded.frames = hmc::sim::make_test_pattern_frames(width, height, max_frames);
      // The default 640x480 head, its intrinsics scaled to the pattern's size.
      loaded.calibration = hmc::model::default_stereo_calibration();
      for (auto* camera : {&loaded.calibration.left, &loaded.calibration.right}) {
        camera->K.row(0) *= width / static_cast<double>(camera->width);
        camera->K.row(1) *= height / static_cast<double>(camera->height);
        camera->width = width;
        camera->height = height;
      }
    }
    fake.validate();
    hmc::model::StereoCalibration serve = loaded.calibration;
    if (!crop.empty()) {
      int width = 0, height = 0;
      if (std::sscanf(crop.c_str(), "%dx%d", &width, &height) != 2 || width <= 0 || height <= 0) {
        throw std::runtime_error("--crop wants WxH, e.g. 320x240, not '" + crop + "'");
      }
      try {
        serve = hmc::model::central_crop(loaded.calibration, width, height);
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(std::string("--crop: ") + e.what());
      }
      fake.sensor_width = width;
      fake.sensor_height = height;
    }
    // The log and the simulated unit outlive the cameras whose renderer uses them.
    std::unique_ptr<ServedLog> served_log;
    if (!served_log_file.empty()) served_log = std::make_unique<ServedLog>(served_log_file);
    std::unique_ptr<hmc::sim::PtuSimulator> unit;
    hmc::sim::FrameRenderer renderer;
    if (with_ptu) {
      if (ptu_link.empty()) {
        ptu_link =
            !write_rig_file.empty()
                ? (std::filesystem::absolute(write_rig_file).parent_path() / "ttyPTU").string()
                : "/tmp/hmc-fake-rig-" + std::to_string(::getpid()) + ".ptu";
      }
      hmc::sim::PtuSimConfig sim_config;
      sim_config.link_path = ptu_link;
      unit = std::make_unique<hmc::sim::PtuSimulator>(sim_config);
      if (!loaded.calibration.ptu) loaded.calibration.ptu = hmc::model::PtuMount{};
      serve.ptu = loaded.calibration.ptu;
      spdlog::info("PTU-D46 simulator on {} ({})", unit->port_path(), unit->slave_path());
      std::printf("ptu: %s\n", unit->port_path().c_str());
      std::fflush(stdout);
    }
    if (loaded.pan_tilt.empty()) loaded.pan_tilt.assign(loaded.frames.left.size(), {0.0, 0.0});
    std::shared_ptr<WorldPairs> world;
    if (world_config) {
      const std::filesystem::path skeletons =
          hmc::find_config_dir(hmc::running_executable(), HMC_SOURCE_CONFIG_DIR) / "skeletons";
      world = std::make_shared<WorldPairs>(*world_config, serve, loaded.t_ns, fake.frame_rate_hz,
                                           skeletons);
      spdlog::info("rendering the world of {} ({}) at the head's angles", recording,
                   world_config->motion);
    }
    if (unit || served_log || world || !crop.empty()) {
      renderer = view_renderer(loaded, serve, unit.get(), world, served_log.get());
    }
    if (check_pair_count > 0 && (!recording.empty() || with_ptu || !crop.empty())) {
      throw std::runtime_error(
          "--check-pairs names each served frame by its pixels: serve a --pattern (no "
          "--recording, --ptu or --crop)");
    }
    hmc::sim::FakeRig rig(std::move(loaded.frames), fake, std::move(renderer));
    if (check_pair_count > 0) return check_pairs(rig, serve, check_pair_count);
    if (!write_rig_file.empty()) {
      write_rig(write_rig_file, serve, fake, sync_mode, pixel_format,
                unit ? unit->port_path() : std::string());
      spdlog::info("wrote {}", write_rig_file);
      // For scripts and tests: the rig file is complete and the cameras listen.
      std::printf("rig: %s\n", write_rig_file.c_str());
      std::fflush(stdout);
    }
    spdlog::info("serving {} frames as {} ({}) and {} ({}); Ctrl-C stops", rig.frames().left.size(),
                 fake.left_serial, fake.left_address, fake.right_serial, fake.right_address);

    GMainLoop* loop = g_main_loop_new(nullptr, FALSE);
    g_unix_signal_add(SIGINT, quit, loop);
    g_unix_signal_add(SIGTERM, quit, loop);
    if (duration_s > 0.0) {
      g_timeout_add(static_cast<guint>(duration_s * 1000.0), quit, loop);
    }
    g_main_loop_run(loop);
    g_main_loop_unref(loop);
    spdlog::info("served {} left and {} right frames", rig.frames_served(0), rig.frames_served(1));
    if (unit) {
      const hmc::sim::SimAngles a = unit->angles();
      const hmc::sim::SimCounters n = unit->counters();
      spdlog::info("PTU simulator: {} commands, {} error replies; at pan {:.4f} tilt {:.4f} rad",
                   n.commands, n.error_replies, a.pan_rad, a.tilt_rad);
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
