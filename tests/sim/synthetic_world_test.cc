// world.yaml, the synthetic world hmc-synth writes beside a recording, is complete: rendering
// it again gives the recording's frames bit for bit and its truth exactly, at any frame order,
// with the subject, scene, placement and PTU overrides the recording was made with. What
// hmc-fake-rig --ptu serves at the simulated angles is this same world.
#include "sim/synth/synthetic_world.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>

#include "drivers/recording/replay_source.h"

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

}  // namespace
}  // namespace hmc::sim
