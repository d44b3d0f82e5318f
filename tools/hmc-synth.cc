// hmc-synth: synthetic stereo recordings of a person with exact ground truth (issue 3).
//
//   hmc-synth --procedural wave --out rec/ [--subject 1|2|3] [--scene plain|cluttered|table]
//             [--distance M] [--seed S] [--frames N] [--fps F] [--set key.path=value]...
//   hmc-synth --motion FILE.bvh --out rec/ [--skeleton NAME] ...
//   hmc-synth --standard --out dir/   the four evaluation sequences (kStandard below) from
//             $HMC_DATA_DIR/motions (default ../shared/data beside the checkout), cluttered
//             scene, subjects 1-3, 10 to 20 s each (--standard-frames caps the length)
//   hmc-synth --random-world SEED --out rec/ [--split dev|test|FILE.yaml] [--frames N]
//             a whole world drawn from SEED (sim/synth/random_world.h): the person, the room,
//             the light, the camera and the motion, from the split's motions and photographs
//             (config/benchmark/) or from all of them; 150 frames unless the split or
//             --frames says otherwise. world.yaml records what was drawn, tags included.
//   --overlay also writes overlay/NNNNNN.png: left images with the ground-truth joints drawn.
//
// --set keys: placement.* (sim/world/motion.h), render.* (sim/render/renderer.h), ptu.*,
// recorder.*, and subject.* / scene.* which override the chosen subject and scene files.
// A scripted PTU: --set 'ptu.keyframes=[[0, 0, 0], [5, 0.3, -0.1]]' ([t_s, pan_rad, tilt_rad],
// linear between keyframes); the rig gets a PTU mount if it has none, and rig.yaml records it.
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cli.h"
#include "core/config.h"
#include "core/data_dir.h"
#include "drivers/recording/recorder.h"
#include "model/calibration.h"
#include "sim/render/renderer.h"
#include "sim/render/scene.h"
#include "sim/render/subject.h"
#include "sim/synth/random_world.h"
#include "sim/synth/synthetic_world.h"
#include "sim/world/bvh.h"
#include "sim/world/motion.h"
#include "sim/world/procedural.h"

namespace {

namespace fs = std::filesystem;
using hmc::config::Range;

struct PtuScriptConfig {
  /// Keyframes [t_s, pan_rad, tilt_rad], linearly interpolated and held beyond the ends; empty
  /// keeps the PTU at zero.
  std::vector<std::array<double, 3>> keyframes;

  template <typename Archive>
  void serialize(Archive& a) {
    a("keyframes", keyframes);
  }
  void validate() const {
    for (std::size_t i = 1; i < keyframes.size(); ++i) {
      if (!(keyframes[i][0] > keyframes[i - 1][0])) {
        throw hmc::config::ConfigError("ptu.keyframes: times must increase (keyframe " +
                                       std::to_string(i) + ")");
      }
    }
  }
};

struct SynthConfig {
  hmc::sim::PlacementConfig placement;
  hmc::sim::RenderConfig render;
  PtuScriptConfig ptu;
  hmc::drivers::RecorderConfig recorder;

  template <typename Archive>
  void serialize(Archive& a) {
    a("placement", placement);
    a("render", render);
    a("ptu", ptu);
    a("recorder", recorder);
  }
};

struct Request {
  std::string motion_file;  // or
  std::string procedural;
  double procedural_duration_s = 20.0;
  std::string skeleton;  // empty: pick from the joint names
  int subject = 1;
  std::string scene = "plain";
  double distance_m = 0;  // 0: keep the config's
  uint64_t seed = 1;
  int frames = 0;  // 0: the whole clip once
  double fps = 30.0;
  fs::path out;
  fs::path rig;
  fs::path config_dir;
  fs::path config_file;
  std::vector<std::string> sets;
  bool overlay = false;
};

std::vector<std::string> sets_with_prefix(const std::vector<std::string>& sets,
                                          const std::string& prefix, bool keep) {
  std::vector<std::string> out;
  for (const auto& s : sets) {
    const bool match = s.rfind(prefix, 0) == 0;
    if (match && keep) out.push_back(s.substr(prefix.size()));
    if (!match && !keep) out.push_back(s);
  }
  return out;
}

void ptu_at(const PtuScriptConfig& script, double t, double& pan, double& tilt) {
  pan = tilt = 0;
  const auto& k = script.keyframes;
  if (k.empty()) return;
  if (t <= k.front()[0]) {
    pan = k.front()[1];
    tilt = k.front()[2];
    return;
  }
  for (std::size_t i = 1; i < k.size(); ++i) {
    if (t <= k[i][0]) {
      const double w = (t - k[i - 1][0]) / (k[i][0] - k[i - 1][0]);
      pan = (1 - w) * k[i - 1][1] + w * k[i][1];
      tilt = (1 - w) * k[i - 1][2] + w * k[i][2];
      return;
    }
  }
  pan = k.back()[1];
  tilt = k.back()[2];
}

void draw_overlay(const cv::Mat& left, const hmc::model::CameraCalibration& calib,
                  const Eigen::Isometry3d& T_cam_W, const hmc::sim::Points& points, cv::Mat& out) {
  using namespace hmc::sim;
  left.copyTo(out);
  std::vector<cv::Point3d> object;
  for (int j = 0; j < hmc::model::kJointCount; ++j) {
    const Eigen::Vector3d p = T_cam_W * points[j];
    object.emplace_back(p.x(), p.y(), p.z());
  }
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = calib.K(r, c);
  }
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cv::Mat(calib.D), image);
  const int bones[][2] = {{kPShoulderL, kPElbowL},    {kPElbowL, kPWristL},
                          {kPShoulderR, kPElbowR},    {kPElbowR, kPWristR},
                          {kPShoulderL, kPShoulderR}, {kPTorso, kPHead}};
  for (const auto& b : bones) {
    cv::line(out, image[b[0]], image[b[1]], cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  }
  for (int j = 0; j < hmc::model::kJointCount; ++j) {
    const cv::Scalar colour = j == kPHead || j == kPTorso ? cv::Scalar(0, 0, 255)
                              : j <= kPWristL             ? cv::Scalar(0, 255, 0)
                                                          : cv::Scalar(255, 0, 0);
    cv::circle(out, image[j], 4, colour, 2, cv::LINE_AA);
    cv::putText(out, std::string(hmc::model::kJointNames[j]), image[j] + cv::Point2d(6, -4),
                cv::FONT_HERSHEY_PLAIN, 0.8, colour, 1, cv::LINE_AA);
  }
}

int render_recording(const Request& req, const SynthConfig& cfg,
                     const hmc::sim::WorldConfig& world_config,
                     const hmc::model::StereoCalibration& calib);

// The rig a recording is rendered through: the given rig.yaml or the default head, with a PTU
// mount when the script moves one, and the floor where the world puts it.
hmc::model::StereoCalibration recording_rig(const Request& req, const SynthConfig& cfg,
                                            double camera_height_m) {
  hmc::model::StereoCalibration calib = req.rig.empty()
                                            ? hmc::model::default_stereo_calibration()
                                            : hmc::model::load_stereo_calibration(req.rig);
  if (!cfg.ptu.keyframes.empty() && !calib.ptu) {
    // A scripted PTU needs a mount; put the cameras on the pan/tilt axes, W = the base frame.
    calib.ptu = hmc::model::PtuMount{};
  }
  // The rendered floor lies camera_height_m below W's origin; the rig says so, as a robot's
  // calibration of its mount would.
  calib.floor = hmc::model::FloorPlane{Eigen::Vector3d(0.0, camera_height_m, 0.0),
                                       Eigen::Vector3d(0.0, -1.0, 0.0)};
  return calib;
}

// Renders one sequence into req.out; returns the frames written.
int synthesize(const Request& req) {
  using namespace hmc;
  SynthConfig cfg = config::load<SynthConfig>(
      req.config_file,
      sets_with_prefix(sets_with_prefix(req.sets, "subject.", false), "scene.", false));
  const sim::SubjectConfig subject =
      sim::load_subject(req.config_dir, req.subject, sets_with_prefix(req.sets, "subject.", true));
  const sim::SceneConfig scene_config =
      sim::load_scene_config(req.config_dir, req.scene, sets_with_prefix(req.sets, "scene.", true));
  if (req.distance_m > 0) cfg.placement.distance_m = req.distance_m;
  if (cfg.placement.subject_height_m == 0) cfg.placement.subject_height_m = subject.height_m;

  const model::StereoCalibration calib = recording_rig(req, cfg, cfg.placement.camera_height_m);

  sim::WorldConfig world_config;
  world_config.motion = !req.procedural.empty()
                            ? "procedural:" + req.procedural
                            : fs::absolute(req.motion_file).lexically_normal().string();
  world_config.procedural_duration_s = req.procedural_duration_s;
  world_config.skeleton_map = req.skeleton;
  world_config.seed = req.seed;
  world_config.placement = cfg.placement;
  world_config.render = cfg.render;
  world_config.subject_id = req.subject;
  world_config.subject = subject;
  world_config.scene_name = req.scene;
  world_config.scene = scene_config;
  return render_recording(req, cfg, world_config, calib);
}

// Renders `world_config` through `calib` into req.out (req.frames frames, or the clip once);
// returns the frames written.
int render_recording(const Request& req, const SynthConfig& cfg,
                     const hmc::sim::WorldConfig& world_config,
                     const hmc::model::StereoCalibration& calib) {
  using namespace hmc;
  sim::SyntheticWorld world(world_config, calib, req.config_dir / "skeletons");
  const std::string& motion_name = world_config.motion;
  const int frames = req.frames > 0 ? req.frames : world.motion().frame_count_at(req.fps);

  drivers::Recorder recorder(req.out, calib, cfg.recorder);
  recorder.write_meta({{"generator", "hmc-synth"},
                       {"motion", motion_name},
                       {"skeleton_map", world.config().skeleton_map},
                       {"subject", std::to_string(world_config.subject_id)},
                       {"subject_description", world_config.subject.description},
                       {"scene", world_config.scene_name},
                       {"seed", std::to_string(world_config.seed)},
                       {"distance_m", fmt::format("{}", world_config.placement.distance_m)},
                       {"fps", fmt::format("{}", req.fps)},
                       {"frames", std::to_string(frames)}});
  sim::write_world(req.out, world.config());
  if (req.overlay) fs::create_directories(req.out / "overlay");

  sim::MotionFrame motion_frame;
  // PNG encoding costs about as much as rendering, so frame i is written on a second thread
  // while frame i + 1 renders; two image sets alternate so neither is overwritten in use.
  // Only one write is in flight at a time (Recorder is thread-compatible).
  std::array<sim::StereoImages, 2> images;
  std::array<StereoFrame, 2> frames_out;
  std::array<sim::PointSet, 2> truths;
  std::array<cv::Mat, 2> overlays;
  std::future<void> writing;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    const int slot = i % 2;
    const double t = i / req.fps;
    double pan = 0, tilt = 0;
    ptu_at(cfg.ptu, t, pan, tilt);
    world.render(static_cast<uint64_t>(i), t, pan, tilt, images[slot]);
    world.points(t, motion_frame);
    truths[slot] = motion_frame.points;
    StereoFrame& frame = frames_out[slot];
    frame.seq = static_cast<uint64_t>(i);
    frame.t_left_ns = static_cast<int64_t>(std::llround(t * 1e9));
    frame.t_right_ns = frame.t_left_ns;
    frame.pan_rad = pan;
    frame.tilt_rad = tilt;
    frame.left = images[slot].left;
    frame.right = images[slot].right;
    if (req.overlay) {
      draw_overlay(images[slot].left, calib.left,
                   world.renderer().T_W_camera(0, pan, tilt).inverse(), truths[slot],
                   overlays[slot]);
    }
    if (writing.valid()) writing.get();  // rethrows a failed write
    writing = std::async(std::launch::async, [&, slot, i] {
      recorder.write(frames_out[slot]);
      std::array<Eigen::Vector3d, model::kJointCount> joints;
      for (int j = 0; j < model::kJointCount; ++j) joints[j] = truths[slot][j];
      recorder.write_truth(frames_out[slot].seq, joints);
      if (req.overlay) {
        cv::imwrite((req.out / "overlay" / fmt::format("{:06d}.png", i)).string(), overlays[slot]);
      }
    });
  }
  if (writing.valid()) writing.get();
  recorder.close();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print(
      "{}: {} frames ({:.1f} s at {} fps) of {} on map {}, subject {}, scene {}: {:.1f} s, "
      "{:.1f} stereo frames/s\n",
      req.out.string(), frames, frames / req.fps, req.fps, motion_name, world.config().skeleton_map,
      world_config.subject.description.empty() ? std::to_string(world_config.subject_id)
                                               : world_config.subject.description,
      world_config.scene_name, seconds, frames / std::max(seconds, 1e-9));
  return frames;
}

// Renders the random world of `seed` drawn from `pool` (issue 25) into req.out.
int synthesize_random(const Request& req, uint64_t seed, const hmc::sim::WorldPool& pool) {
  using namespace hmc;
  SynthConfig cfg = config::load<SynthConfig>(req.config_file, req.sets);
  const sim::WorldConfig world = sim::sample_random_world(seed, pool);
  const model::StereoCalibration calib = recording_rig(req, cfg, world.placement.camera_height_m);
  return render_recording(req, cfg, world, calib);
}

// The standard set, modelled on the paper's evaluation sequences.
struct StandardSequence {
  const char* name;
  const char* motion;
  int subject;
  double distance_m;
};
constexpr StandardSequence kStandard[] = {
    {"arm_waving", "bn_wave-both-hands_normal_001.bvh", 1, 2.5},
    {"object_manipulation", "cmu_002_06.bvh", 2, 2.8},
    {"fitness", "bn_raise-up-both-hands_normal_001.bvh", 3, 3.0},
    {"gesturing", "bn_guide_normal_001.bvh", 1, 2.2},
};

fs::path default_data_dir() {
  if (const char* env = std::getenv("HMC_DATA_DIR")) return env;
  return fs::path(HMC_DEFAULT_DATA_DIR);  // found at configure time, see HmcDependencies.cmake
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hmc-synth: synthetic stereo recordings of a person with ground truth"};
  Request req;
  bool standard = false;
  std::string data_dir;
  std::string out;
  std::string rig, config_dir, config_file;
  int max_standard_frames = 600;
  auto* source = app.add_option_group("motion", "where the motion comes from");
  source->add_option("--motion", req.motion_file, "a BVH file");
  source->add_option("--procedural", req.procedural,
                     "a built-in motion: wave, reach, exercise, steps, crossing");
  source->add_flag("--standard", standard, "the four standard evaluation sequences");
  uint64_t random_seed = 0;
  source
      ->add_option("--random-world", random_seed,
                   "a whole world drawn from SEED (people, room, light, camera, motion); "
                   "world.yaml says what was drawn")
      ->check(hmc::cli::integer(0));
  std::string split;
  app.add_option("--split", split,
                 "with --random-world: draw only from this benchmark split's motions and "
                 "photographs (dev, test, or a split YAML; default: every motion and photograph)");
  source->require_option(1);
  app.add_option("--out", out, "output recording directory (or parent, with --standard)")
      ->required();
  app.add_option("--subject", req.subject, "subject profile (config/subjects/subjectN.yaml)");
  app.add_option("--scene", req.scene, "plain | cluttered | table (config/scenes/)");
  app.add_option("--distance", req.distance_m, "distance of the person from the rig, m")
      ->check(hmc::cli::number(0.5, 8.0));
  app.add_option("--seed", req.seed, "seed of the camera noise and drifts")
      ->check(hmc::cli::integer(0));
  app.add_option("--frames", req.frames, "frames to write; 0 plays the clip once")
      ->check(hmc::cli::integer(0));
  app.add_option("--fps", req.fps, "output frame rate")->check(hmc::cli::number(1.0, 240.0));
  app.add_option("--duration", req.procedural_duration_s, "length of a procedural motion, s")
      ->check(hmc::cli::number(0.5, 3600.0));
  app.add_option("--skeleton", req.skeleton, "skeleton map name (default: from joint names)");
  app.add_option("--rig", rig, "rig.yaml (default: model's default Bumblebee-like head)");
  app.add_option("--config", config_file, "YAML with placement/render/ptu/recorder keys");
  app.add_option(
      "--config-dir", config_dir,
      "where subjects/, scenes/, skeletons/ are (default: the shared data, "
      "../share/hmc/config beside the binary's directory, or the source tree's config/)");
  app.add_option("--set", req.sets, "key.path=value override")->allow_extra_args(false);
  app.add_flag("--overlay", req.overlay, "also write overlay/ with the truth joints drawn");
  app.add_option("--data-dir", data_dir,
                 "data for --standard (default $HMC_DATA_DIR or "
                 "../shared/data)");
  app.add_option("--standard-frames", max_standard_frames,
                 "most frames per standard sequence (0: whole clips)")
      ->check(hmc::cli::integer(0));
  hmc::cli::exit_codes(app, {{0, "done"},
                             {1, "failure (an input that cannot be read, a render that fails)"},
                             {2, "bad command line or config"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;
  req.out = out;
  req.rig = rig;
  req.config_file = config_file;
  try {
    if (config_dir.empty()) {
      config_dir = hmc::find_config_dir(hmc::running_executable(), HMC_SOURCE_CONFIG_DIR).string();
    }
    req.config_dir = config_dir;
    const auto motions_dir = [&] {
      const fs::path data = data_dir.empty() ? default_data_dir() : fs::path(data_dir);
      const fs::path motions = data / "motions";
      if (!fs::is_directory(motions)) {
        throw std::runtime_error(motions.string() +
                                 " does not exist; set HMC_DATA_DIR or --data-dir to the shared "
                                 "data directory (with motions/*.bvh)");
      }
      return motions;
    };
    if (app.count("--random-world") > 0) {
      hmc::sim::WorldPool pool;
      if (!split.empty()) {
        const hmc::sim::BenchmarkSplitConfig s = hmc::sim::load_benchmark_split(config_dir, split);
        pool = hmc::sim::make_pool(s, motions_dir(), config_dir);
        if (req.frames == 0) req.frames = s.frames;
      } else {
        pool.motions_dir = motions_dir();
        pool.skeletons_dir = fs::path(config_dir) / "skeletons";
        std::vector<std::string> files;
        for (const auto& e : fs::directory_iterator(pool.motions_dir)) {
          if (e.path().extension() == ".bvh") files.push_back(e.path().filename().string());
        }
        std::sort(files.begin(), files.end());
        pool.motions = files;
        for (const std::string& name : hmc::sim::procedural_motion_names()) {
          pool.motions.push_back("procedural:" + name);
        }
        pool.photos = hmc::sim::real_photographs();
      }
      if (req.frames == 0) req.frames = 150;
      synthesize_random(req, random_seed, pool);
      return 0;
    }
    if (!standard) {
      synthesize(req);
      return 0;
    }
    const fs::path motions = motions_dir();
    uint64_t index = 0;
    for (const StandardSequence& s : kStandard) {
      Request r = req;
      r.motion_file = (motions / s.motion).string();
      r.subject = s.subject;
      r.scene = "cluttered";
      r.distance_m = s.distance_m;
      r.seed = req.seed * 100 + index++;
      r.out = req.out / s.name;
      if (r.frames == 0) {
        // Short clips (the Bandai Namco ones last 2 to 7 s) play back and forth to at least
        // 10 s, so every sequence is long enough to score a tracker on.
        const hmc::sim::Bvh bvh = hmc::sim::load_bvh(r.motion_file);
        const int whole = static_cast<int>(std::floor(bvh.duration_s() * r.fps));
        const int at_least = static_cast<int>(10.0 * r.fps);
        r.frames = max_standard_frames > 0
                       ? std::min(std::max(whole, at_least), max_standard_frames)
                       : std::max(whole, at_least);
      }
      synthesize(r);
    }
  } catch (const hmc::config::ConfigError& e) {
    fmt::print(stderr, "hmc-synth: bad config: {}\n", e.what());
    return hmc::cli::kExitUsage;
  } catch (const std::exception& e) {
    fmt::print(stderr, "hmc-synth: {}\n", e.what());
    return hmc::cli::kExitRuntime;
  }
  return 0;
}
