// hmc-fake-rig: serves a recording (or a test pattern) as two GigE Vision cameras through
// Aravis' fake camera, so the live path runs with no hardware. Run it, and the program that
// connects to it, inside one private network namespace:
//
//   tools/run-in-netns.sh sh -c 'hmc-fake-rig --recording rec --write-rig /tmp/rig.yaml &
//                                 sleep 1; hmc-track --live --rig /tmp/rig.yaml ...'
//
// Stops on SIGINT or SIGTERM, or after --duration seconds.
#include <glib-unix.h>
#include <glib.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/logging.h"
#include "drivers/recording/replay_source.h"
#include "model/calibration.h"
#include "sim/fake_rig/fake_rig.h"

namespace {

struct Loaded {
  hmc::sim::ServedFrames frames;
  hmc::model::StereoCalibration calibration;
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
  }
  if (out.frames.left.empty()) throw std::runtime_error("recording " + dir + " has no frames");
  return out;
}

// A live rig.yaml naming the fake cameras beside the calibration (DESIGN.md).
void write_rig(const std::string& file, const hmc::model::StereoCalibration& calibration,
               const hmc::sim::FakeRigConfig& fake, const std::string& sync_mode,
               const std::string& pixel_format) {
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
  YAML::Emitter emitter;
  emitter << root;
  std::ofstream out(file);
  out << emitter.c_str() << "\n";
  if (!out) throw std::runtime_error("cannot write " + file);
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
    hmc::sim::FakeRig rig(std::move(loaded.frames), fake);
    if (!write_rig_file.empty()) {
      write_rig(write_rig_file, loaded.calibration, fake, sync_mode, pixel_format);
      spdlog::info("wrote {}", write_rig_file);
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
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
