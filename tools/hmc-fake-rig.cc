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
// angles of the moment: the recording's image is warped by the rotation from the angles it was
// recorded at (frames.csv pan/tilt) to the simulator's current ones. A pure rotation of a
// camera about its centre maps its image by the homography K R K^-1 (R: old camera
// coordinates into the new camera's, through the mount of rig.yaml `ptu`, or the camera on the
// rotation axes when the recording has none, which is also what --write-rig then writes).
// This is exact for the rotation and ignores the parallax of the camera's offset from the
// axes (centimetres against metres to the scene); what was outside the recorded view is black.
//
// Stops on SIGINT or SIGTERM, or after --duration seconds.
#include <glib-unix.h>
#include <glib.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/core/eigen.hpp>
#include <stdexcept>
#include <string>

#include "core/logging.h"
#include "drivers/recording/replay_source.h"
#include "model/calibration.h"
#include "sim/fake_rig/fake_rig.h"
#include "sim/ptu/ptu_simulator.h"

namespace {

struct Loaded {
  hmc::sim::ServedFrames frames;
  hmc::model::StereoCalibration calibration;
  std::vector<std::pair<double, double>> pan_tilt;  ///< recorded angles per frame, rad
};

Loaded load_recording(const std::string& dir, int max_frames) {
  hmc::drivers::ReplayConfig replay;
  replay.max_frames = max_frames;
  hmc::drivers::ReplaySource source(dir, replay);
  Loaded out;
  out.calibration = source.calibration();
  hmc::StereoFrame frame;
  while (source.next(frame)) {
    out.frames.left.push_back(frame.left.clone());
    out.frames.right.push_back(frame.right.clone());
    out.pan_tilt.emplace_back(frame.pan_rad, frame.tilt_rad);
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

/// R_W_C of the left camera at these angles (model/calibration.h: T_W_base Ry Rx T_tilt_C).
Eigen::Matrix3d R_W_C(const hmc::model::PtuMount& m, double pan_rad, double tilt_rad) {
  return m.T_W_base.linear() * Eigen::AngleAxisd(pan_rad, Eigen::Vector3d::UnitY()).matrix() *
         Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).matrix() * m.T_tilt_cam.linear();
}

cv::Matx33d to_cv(const Eigen::Matrix3d& m) {
  cv::Matx33d out;
  cv::eigen2cv(m, out);
  return out;
}

/// Renders each fill as seen at the simulator's current angles (see the file comment).
hmc::sim::FrameRenderer pan_tilt_renderer(const Loaded& loaded, hmc::sim::PtuSimulator& unit) {
  const hmc::model::StereoCalibration& c = loaded.calibration;
  const hmc::model::PtuMount mount = *c.ptu;
  const std::array<Eigen::Matrix3d, 2> K{c.left.K, c.right.K};
  const Eigen::Matrix3d R_right_left = c.R;
  const std::vector<std::pair<double, double>> recorded = loaded.pan_tilt;
  return [mount, K, R_right_left, recorded, &unit](int camera, std::size_t index,
                                                   const cv::Mat& served, cv::Mat& out) {
    const hmc::sim::SimAngles now = unit.angles();
    const auto [pan0, tilt0] = index < recorded.size() ? recorded[index] : std::pair{0.0, 0.0};
    // Left camera coordinates of the recorded view into the current view's.
    Eigen::Matrix3d R_now_then =
        R_W_C(mount, now.pan_rad, now.tilt_rad).transpose() * R_W_C(mount, pan0, tilt0);
    if (camera == 1) R_now_then = R_right_left * R_now_then * R_right_left.transpose();
    hmc::sim::warp_view(served, hmc::sim::rotation_homography(to_cv(K[camera]), to_cv(R_now_then)),
                        out);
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
  hmc::sim::FakeRigConfig fake;
  auto* source = app.add_option("--recording", recording, "recording directory to serve");
  app.add_option("--pattern", pattern, "serve a generated test pattern of WxH instead")
      ->excludes(source);
  app.add_option("--frames", max_frames, "frames to load and serve in a loop")
      ->check(CLI::PositiveNumber);
  app.add_option("--fps", fake.frame_rate_hz, "free-run frame rate until the driver sets one");
  app.add_option("--loss", fake.packet_loss, "fraction of GVSP packets to drop")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--left-address", fake.left_address);
  app.add_option("--right-address", fake.right_address);
  app.add_option("--left-serial", fake.left_serial);
  app.add_option("--right-serial", fake.right_serial);
  app.add_option("--write-rig", write_rig_file,
                 "write a live rig.yaml (calibration + these cameras) for hmc-track --live");
  app.add_option("--sync", sync_mode, "sync.mode written to --write-rig")
      ->check(CLI::IsMember({"timestamp", "software_trigger"}));
  app.add_option("--pixel-format", pixel_format, "pixel format written to --write-rig");
  app.add_option("--duration", duration_s, "stop after this many seconds (0: until a signal)");
  app.add_flag("--ptu", with_ptu,
               "simulate a PTU-D46 on a pty and serve the view at its current pan/tilt");
  app.add_option("--ptu-link", ptu_link,
                 "stable symlink to the PTU pty (default: ttyPTU beside --write-rig, else "
                 "/tmp/hmc-fake-rig-<pid>.ptu)");
  CLI11_PARSE(app, argc, argv);

  hmc::LogConfig log_config;
  hmc::LoggingSession logging(log_config, "hmc-fake-rig");
  try {
    Loaded loaded;
    if (!recording.empty()) {
      loaded = load_recording(recording, max_frames);
    } else {
      int width = 640, height = 480;
      if (!pattern.empty() && std::sscanf(pattern.c_str(), "%dx%d", &width, &height) != 2) {
        throw std::runtime_error("--pattern wants WxH, e.g. 640x480, not '" + pattern + "'");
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
    // The simulated unit outlives the cameras whose renderer reads it.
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
      if (loaded.pan_tilt.empty()) loaded.pan_tilt.assign(loaded.frames.left.size(), {0.0, 0.0});
      renderer = pan_tilt_renderer(loaded, *unit);
      spdlog::info("PTU-D46 simulator on {} ({})", unit->port_path(), unit->slave_path());
      std::printf("ptu: %s\n", unit->port_path().c_str());
      std::fflush(stdout);
    }
    hmc::sim::FakeRig rig(std::move(loaded.frames), fake, std::move(renderer));
    if (!write_rig_file.empty()) {
      write_rig(write_rig_file, loaded.calibration, fake, sync_mode, pixel_format,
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
