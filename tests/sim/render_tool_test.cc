// End to end: hmc-synth writes a recording that ReplaySource reads back, whose truth.csv
// joints project onto the rendered person's skin; bad input fails with a clear message.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "drivers/recording/replay_source.h"
#include "model/calibration.h"

namespace hmc {
namespace {

namespace fs = std::filesystem;
const std::string kTool = std::string(HMC_BINARY_DIR) + "/tools/hmc-synth";

struct ToolRun {
  int status = -1;
  std::string output;
};

ToolRun run(const std::string& args) {
  ToolRun r;
  FILE* pipe = popen((kTool + " " + args + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buffer[512];
  while (fgets(buffer, sizeof buffer, pipe)) r.output += buffer;
  r.status = pclose(pipe);
  return r;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hmc_render_tool_test_" + name);
  fs::remove_all(dir);
  return dir;
}

cv::Mat to_cv(const Eigen::Matrix3d& m) {
  cv::Mat out(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

bool skin_coloured(const cv::Mat& bgr, const cv::Point2d& p) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  if (u < 1 || v < 1 || u + 1 >= bgr.cols || v + 1 >= bgr.rows) return false;
  cv::Mat patch;
  cv::medianBlur(bgr(cv::Rect(u - 1, v - 1, 3, 3)).clone(), patch, 3);
  cv::Mat ycrcb;
  cv::cvtColor(patch, ycrcb, cv::COLOR_BGR2YCrCb);
  const cv::Vec3b c = ycrcb.at<cv::Vec3b>(1, 1);
  return c[1] >= 133 && c[1] <= 180 && c[2] >= 77 && c[2] <= 127;
}

TEST(SynthTool, RecordingReplaysWithTruthOnSkin) {
  const fs::path dir = fresh_dir("replay");
  const ToolRun r =
      run("--procedural exercise --frames 5 --subject 2 --scene plain --distance 2.2 "
          "--seed 4 --overlay --out " +
          dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  drivers::ReplaySource replay(dir);
  ASSERT_EQ(replay.frame_count(), 5u);
  ASSERT_TRUE(replay.has_truth());
  ASSERT_EQ(replay.truth().size(), 5u);
  EXPECT_EQ(replay.meta().at("generator"), "hmc-synth");
  EXPECT_EQ(replay.meta().at("subject"), "2");
  EXPECT_TRUE(fs::exists(dir / "overlay" / "000004.png"));
  const model::StereoCalibration& calib = replay.calibration();
  const model::StereoCalibration expected = model::default_stereo_calibration();
  EXPECT_NEAR(calib.left.K(0, 0), expected.left.K(0, 0), 1e-6);
  EXPECT_NEAR(calib.baseline(), expected.baseline(), 1e-9);
  ASSERT_EQ(calib.left.D.size(), expected.left.D.size());
  // The rendered floor is in rig.yaml: the standing person's hips are 0.7-1.2 m above it.
  ASSERT_TRUE(calib.floor.has_value()) << "rig.yaml needs the floor";
  for (const auto& row : replay.truth()) {
    const double pelvis_height = calib.floor->height_of(row.joints_W[model::kTorsoJoint]);
    EXPECT_GT(pelvis_height, 0.7);
    EXPECT_LT(pelvis_height, 1.2);
  }

  StereoFrame frame;
  int frames = 0, on_skin = 0;
  while (replay.next(frame)) {
    ASSERT_EQ(frame.seq, static_cast<uint64_t>(frames));
    EXPECT_EQ(frame.t_left_ns, static_cast<int64_t>(std::llround(frames * 1e9 / 30.0)));
    ASSERT_EQ(frame.left.size(), cv::Size(640, 480));
    ASSERT_EQ(frame.left.type(), CV_8UC3);
    const std::ptrdiff_t row = drivers::find_truth(replay.truth(), frame.seq);
    ASSERT_GE(row, 0);
    const auto& joints = replay.truth()[row].joints_W;
    // Without a PTU, W is the left camera frame; the right camera is R, T from rig.yaml.
    std::vector<cv::Point3d> object;
    for (const int j : {model::kHeadJoint, model::kWristL, model::kWristR}) {
      object.emplace_back(joints[j].x(), joints[j].y(), joints[j].z());
    }
    bool all = true;
    for (int cam = 0; cam < 2; ++cam) {
      cv::Vec3d rvec(0, 0, 0), tvec(0, 0, 0);
      if (cam == 1) {
        cv::Rodrigues(to_cv(calib.R), rvec);
        tvec = cv::Vec3d(calib.T.x(), calib.T.y(), calib.T.z());
      }
      const model::CameraCalibration& c = cam == 0 ? calib.left : calib.right;
      std::vector<cv::Point2d> px;
      cv::projectPoints(object, rvec, tvec, to_cv(c.K), cv::Mat(c.D), px);
      for (const auto& p : px) all = all && skin_coloured(cam == 0 ? frame.left : frame.right, p);
    }
    on_skin += all ? 1 : 0;
    ++frames;
  }
  EXPECT_EQ(frames, 5);
  EXPECT_GE(on_skin, 3) << "head and both wrists on skin-coloured pixels in both images";
  fs::remove_all(dir);
}

TEST(SynthTool, ScriptedPanTiltIsRecorded) {
  const fs::path dir = fresh_dir("ptu");
  const ToolRun r = run("--procedural wave --frames 4 --out " + dir.string() +
                        " --set 'ptu.keyframes=[[0, 0, 0], [0.1, 0.2, -0.1]]'"
                        " --set render.effects.read_noise=0");
  ASSERT_EQ(r.status, 0) << r.output;
  drivers::ReplaySource replay(dir);
  ASSERT_EQ(replay.rows().size(), 4u);
  EXPECT_NEAR(replay.rows()[0].pan_rad, 0.0, 1e-9);
  EXPECT_NEAR(replay.rows()[1].pan_rad, 0.2 / 3, 1e-6);
  EXPECT_NEAR(replay.rows()[3].pan_rad, 0.2, 1e-9);
  EXPECT_NEAR(replay.rows()[3].tilt_rad, -0.1, 1e-9);
  EXPECT_TRUE(replay.calibration().ptu.has_value()) << "rig.yaml needs the PTU mount";
  fs::remove_all(dir);
}

TEST(SynthTool, BadInputFailsClearly) {
  const fs::path dir = fresh_dir("bad");
  ToolRun r = run("--procedural wave --frames 1 --scene garden --out " + dir.string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("unknown scene 'garden'"), std::string::npos) << r.output;
  r = run("--procedural wave --frames 1 --subject 7 --out " + dir.string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("unknown subject 7"), std::string::npos) << r.output;
  r = run("--motion /nonexistent/walk.bvh --frames 1 --out " + dir.string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("/nonexistent/walk.bvh"), std::string::npos) << r.output;
  r = run("--procedural wave --frames 1 --set render.exposure_s=5 --out " + dir.string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("render.exposure_s"), std::string::npos) << r.output;
  r = run("--frames 1 --out " + dir.string());
  EXPECT_NE(r.status, 0) << "a motion source is required";
  EXPECT_FALSE(fs::exists(dir / "frames.csv"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hmc
