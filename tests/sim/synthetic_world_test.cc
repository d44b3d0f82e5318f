// world.yaml, the synthetic world hmc-synth writes beside a recording, is complete: rendering
// it again gives the recording's frames bit for bit and its truth exactly, at any frame order,
// with the subject, scene, placement and PTU overrides the recording was made with. What
// hmc-fake-rig --ptu serves at the simulated angles is this same world. Bystanders come
// through world.yaml too, and stay out of the truth.
#include "sim/synth/synthetic_world.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>

#include "drivers/recording/replay_source.h"
#include "sim/render/body.h"

namespace hmc::sim {
namespace {

namespace fs = std::filesystem;

int run_synth(const std::string& args, std::string& output) {
  FILE* pipe =
      popen((std::string(HMC_BINARY_DIR) + "/tools/hmc-synth " + args + " 2>&1").c_str(), "r");
  if (!pipe) return -1;
  char buffer[512];
  while (fgets(buffer, sizeof buffer, pipe)) output += buffer;
  return pclose(pipe);
}

class SyntheticWorldTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("hmc_synthetic_world_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    std::string output;
    // Overrides of every part of the world, so a world.yaml that forgot one would render
    // something else.
    status_ = run_synth(
        "--procedural reach --frames 4 --subject 3 --scene cluttered --distance 2.3 --seed 9 "
        "--set placement.lateral_m=0.25 --set subject.height_m=1.7 "
        "--set scene.light.ambient=0.7 --set render.exposure_s=0.02 "
        "--set 'ptu.keyframes=[[0, 0, 0], [0.1, 0.15, -0.05]]' --out " +
            dir_.string(),
        output);
    output_ = output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static fs::path dir_;
  static int status_;
  static std::string output_;
};
fs::path SyntheticWorldTest::dir_;
int SyntheticWorldTest::status_ = -1;
std::string SyntheticWorldTest::output_;

TEST_F(SyntheticWorldTest, WorldFileRendersTheRecordingAgainBitForBit) {
  ASSERT_EQ(status_, 0) << output_;
  ASSERT_TRUE(fs::exists(dir_ / kWorldFileName));
  const WorldConfig world_config = load_world(dir_);
  EXPECT_EQ(world_config.motion, "procedural:reach");
  EXPECT_EQ(world_config.subject_id, 3);
  EXPECT_DOUBLE_EQ(world_config.subject.height_m, 1.7);
  EXPECT_DOUBLE_EQ(world_config.placement.lateral_m, 0.25);
  EXPECT_EQ(world_config.seed, 9u);

  drivers::ReplaySource replay(dir_);
  std::vector<StereoFrame> recorded;
  StereoFrame frame;
  while (replay.next(frame)) {
    recorded.push_back(frame);
    recorded.back().left = frame.left.clone();
    recorded.back().right = frame.right.clone();
  }
  ASSERT_EQ(recorded.size(), 4u);
  const double fps = std::stod(replay.meta().at("fps"));
  SyntheticWorld world(world_config, replay.calibration(),
                       fs::path(HMC_SOURCE_DIR) / "config" / "skeletons");
  StereoImages images;
  MotionFrame points;
  // Out of order: nothing but (frame, time, angles) decides a frame.
  for (const int i : {3, 0, 2, 1}) {
    const StereoFrame& f = recorded[static_cast<std::size_t>(i)];
    // hmc-synth's frame time, of which frames.csv keeps the nanoseconds.
    const double t_s = static_cast<double>(f.seq) / fps;
    EXPECT_NEAR(1e9 * t_s, static_cast<double>(f.t_left_ns), 1.0);
    world.render(f.seq, t_s, f.pan_rad, f.tilt_rad, images);
    ASSERT_EQ(images.left.size(), f.left.size());
    EXPECT_EQ(cv::norm(images.left, f.left, cv::NORM_INF), 0.0) << "left frame " << i;
    EXPECT_EQ(cv::norm(images.right, f.right, cv::NORM_INF), 0.0) << "right frame " << i;
    world.points(t_s, points);
    const std::ptrdiff_t row = drivers::find_truth(replay.truth(), f.seq);
    ASSERT_GE(row, 0);
    for (int j = 0; j < model::kJointCount; ++j) {
      EXPECT_EQ((points.points[j] - replay.truth()[row].joints_W[j]).norm(), 0.0)
          << "joint " << j << " of frame " << i;
    }
  }
  // A turned head sees something else: the test above could not pass on a constant image.
  const StereoFrame& f = recorded[3];
  world.render(f.seq, 1e-9 * static_cast<double>(f.t_left_ns), f.pan_rad + 0.2, f.tilt_rad, images);
  EXPECT_GT(cv::norm(images.left, f.left, cv::NORM_L1) / f.left.total(), 5.0);
}

TEST_F(SyntheticWorldTest, BadWorldFileNamesTheFileAndKey) {
  ASSERT_EQ(status_, 0) << output_;
  const fs::path bad = dir_.string() + "-bad";
  fs::create_directories(bad);
  std::ifstream in(dir_ / kWorldFileName);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find("lateral_m:");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 10, "latteral_m:");
  std::ofstream(bad / kWorldFileName) << text;
  try {
    load_world(bad);
    ADD_FAILURE() << "a misspelt key loaded";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find((bad / kWorldFileName).string()), std::string::npos) << what;
    EXPECT_NE(what.find("placement.latteral_m"), std::string::npos) << what;
  }
  fs::remove_all(bad);
  EXPECT_THROW(load_world(bad), config::ConfigError) << "no world.yaml at all";
}

const fs::path kConfigDir = fs::path(HMC_SOURCE_DIR) / "config";

WorldConfig world_with_bystanders() {
  WorldConfig w;
  w.motion = "procedural:wave";
  w.seed = 5;
  w.subject_id = 1;
  w.subject = load_subject(kConfigDir, 1);
  w.placement.subject_height_m = w.subject.height_m;
  w.scene_name = "plain";
  w.scene = load_scene_config(kConfigDir, "plain");
  BystanderConfig walker;
  walker.motion = "procedural:steps";
  walker.procedural_duration_s = 6;
  walker.placement.distance_m = 3.4;
  walker.placement.lateral_m = 0.9;
  walker.placement.heading_rad = 0.4;
  walker.subject = load_subject(kConfigDir, 2);
  w.bystanders.push_back(walker);
  BystanderConfig waver;
  waver.motion = "procedural:exercise";
  waver.placement.distance_m = 3.0;
  waver.placement.lateral_m = -1.0;
  waver.subject = load_subject(kConfigDir, 3);
  w.bystanders.push_back(waver);
  return w;
}

int body_pixels(const cv::Mat& labels) {
  int n = 0;
  for (int i = 0; i < static_cast<int>(labels.total()); ++i) {
    n += labels.data[i] >= static_cast<uint8_t>(SurfaceLabel::kSkin);
  }
  return n;
}

TEST(SyntheticWorld, BystandersRoundTripThroughWorldFileAndRenderAgainBitForBit) {
  const fs::path dir =
      fs::temp_directory_path() / ("hmc_bystanders_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const WorldConfig written = world_with_bystanders();
  write_world(dir, written);
  const WorldConfig loaded = load_world(dir);
  ASSERT_EQ(loaded.bystanders.size(), 2u);
  EXPECT_EQ(loaded.bystanders[0].motion, "procedural:steps");
  EXPECT_DOUBLE_EQ(loaded.bystanders[0].placement.heading_rad, 0.4);
  EXPECT_DOUBLE_EQ(loaded.bystanders[1].subject.height_m, written.bystanders[1].subject.height_m);
  EXPECT_EQ(config::dump(loaded), config::dump(written));

  const model::StereoCalibration calib = model::default_stereo_calibration();
  const fs::path skeletons = kConfigDir / "skeletons";
  SyntheticWorld a(written, calib, skeletons), b(loaded, calib, skeletons);
  WorldConfig alone_config = written;
  alone_config.bystanders.clear();
  SyntheticWorld alone(alone_config, calib, skeletons);
  EXPECT_EQ(a.config().bystanders[0].skeleton_map, "procedural") << "the map is recorded";
  StereoImages ia, ib, ialone;
  MotionFrame pa, palone;
  for (int i = 0; i < 3; ++i) {
    const double t = 0.5 + i / 30.0;
    a.render(i, t, 0, 0, ia);
    b.render(i, t, 0, 0, ib);
    alone.render(i, t, 0, 0, ialone);
    EXPECT_EQ(cv::norm(ia.left, ib.left, cv::NORM_INF), 0.0) << "frame " << i;
    EXPECT_EQ(cv::norm(ia.right, ib.right, cv::NORM_INF), 0.0) << "frame " << i;
    // The bystanders are in both images, and not in the truth.
    EXPECT_GT(body_pixels(ia.left_labels), body_pixels(ialone.left_labels) + 2000) << i;
    EXPECT_GT(body_pixels(ia.right_labels), body_pixels(ialone.right_labels) + 2000) << i;
    a.points(t, pa);
    alone.points(t, palone);
    for (int j = 0; j < kPointCount; ++j) EXPECT_EQ((pa.points[j] - palone.points[j]).norm(), 0.0);
  }
  fs::remove_all(dir);
}

TEST(SyntheticWorld, ABystanderWithoutMotionNamesTheKey) {
  const fs::path dir =
      fs::temp_directory_path() / ("hmc_bystanders_bad_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / kWorldFileName)
      << "motion: procedural:wave\nbystanders:\n  - {motion: \"\"}\n";
  try {
    load_world(dir);
    ADD_FAILURE() << "a bystander without motion loaded";
  } catch (const config::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bystanders[0]"), std::string::npos) << what;
    EXPECT_NE(what.find("motion"), std::string::npos) << what;
  }
  WorldConfig w = world_with_bystanders();
  w.bystanders[1].motion = "procedural:moonwalk";
  try {
    SyntheticWorld world(w, model::default_stereo_calibration(), kConfigDir / "skeletons");
    ADD_FAILURE() << "an unknown bystander motion opened";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bystanders[1]"), std::string::npos) << what;
    EXPECT_NE(what.find("moonwalk"), std::string::npos) << what;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hmc::sim
