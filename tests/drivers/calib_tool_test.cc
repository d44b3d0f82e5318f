// hmc-calib as a program: a stereo calibration writes ROS's camera_info files beside rig.yaml,
// and --from-ros turns them back into a rig.yaml that model::load_stereo_calibration reads.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "model/calibration.h"
#include "model/ros_camera_info.h"

namespace {

namespace fs = std::filesystem;

const std::string kCalib = std::string(HMC_BINARY_DIR) + "/tools/hmc-calib";
const fs::path kOpenCvData = "/usr/share/doc/opencv-doc/examples/data";

fs::path make_temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("hmc_calib_tool_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

struct Result {
  int exit_code = -1;
  std::string out;  ///< stdout and stderr
};

Result run_calib(const std::vector<std::string>& args, const fs::path& dir) {
  std::string cmd = kCalib;
  for (const std::string& a : args) cmd += " '" + a + "'";
  const fs::path log = dir / "log.txt";
  cmd += " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  Result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(log);
  r.out.assign(std::istreambuf_iterator<char>(in), {});
  return r;
}

// OpenCV's 13 sample pairs (as tests/drivers/calib_test.cc), squares of 25 mm.
TEST(CalibTool, StereoCalibrationWritesRosFilesThatFromRosTurnsBackIntoTheRig) {
  const fs::path dir = make_temp_dir("roundtrip");
  const Result cal = run_calib({"--list", (kOpenCvData / "stereo_calib.xml").string(), "--board",
                                "9x6", "--square", "0.025", "--out", (dir / "rig.yaml").string()},
                               dir);
  ASSERT_EQ(cal.exit_code, 0) << cal.out;
  ASSERT_TRUE(fs::exists(dir / "left_camera_info.yaml")) << cal.out;
  ASSERT_TRUE(fs::exists(dir / "right_camera_info.yaml")) << cal.out;
  const auto left = hmc::model::load_ros_camera_info(dir / "left_camera_info.yaml");
  const auto right = hmc::model::load_ros_camera_info(dir / "right_camera_info.yaml");
  EXPECT_EQ(left.width, 640);
  // Joint mode calibrates with OpenCV's rational model (stereo_calib's flags): 8 terms.
  EXPECT_EQ(right.distortion_model, "rational_polynomial");
  EXPECT_EQ(right.D.size(), 8u);
  EXPECT_LT(right.P(0, 3), 0.0);  // Tx = -fx' * baseline

  const fs::path from_ros = dir / "from_ros" / "rig.yaml";
  fs::create_directories(from_ros.parent_path());
  const Result back =
      run_calib({"--from-ros", (dir / "left_camera_info.yaml").string(),
                 (dir / "right_camera_info.yaml").string(), "--out", from_ros.string()},
                dir);
  ASSERT_EQ(back.exit_code, 0) << back.out;
  const auto original = hmc::model::load_stereo_calibration(dir / "rig.yaml");
  const auto rebuilt = hmc::model::load_stereo_calibration(from_ros);
  EXPECT_EQ(rebuilt.left.width, original.left.width);
  EXPECT_EQ(rebuilt.right.height, original.right.height);
  EXPECT_LT((rebuilt.left.K - original.left.K).norm(), 1e-9);
  EXPECT_LT((rebuilt.right.K - original.right.K).norm(), 1e-9);
  ASSERT_EQ(rebuilt.right.D.size(), original.right.D.size());
  for (std::size_t i = 0; i < original.right.D.size(); ++i) {
    EXPECT_NEAR(rebuilt.right.D[i], original.right.D[i], 1e-9);
  }
  EXPECT_LT((rebuilt.R - original.R).norm(), 1e-9);
  EXPECT_LT((rebuilt.T - original.T).norm(), 1e-6);
  // The sample head's baseline is 3.3 squares: 8.4 cm.
  EXPECT_NEAR(rebuilt.baseline(), 0.084, 0.002);
}

TEST(CalibTool, FromRosFailsNamingTheFileForSwappedOrMissingFiles) {
  const fs::path dir = make_temp_dir("errors");
  const auto ros = hmc::model::ros_camera_info_from_rig(hmc::model::default_stereo_calibration());
  hmc::model::save_ros_camera_info(ros.left, dir / "left.yaml");
  hmc::model::save_ros_camera_info(ros.right, dir / "right.yaml");

  Result r = run_calib({"--from-ros", (dir / "right.yaml").string(), (dir / "left.yaml").string(),
                        "--out", (dir / "rig.yaml").string()},
                       dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("swapped"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find((dir / "right.yaml").string()), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "rig.yaml"));

  r = run_calib({"--from-ros", (dir / "left.yaml").string(), (dir / "nothing.yaml").string(),
                 "--out", (dir / "rig.yaml").string()},
                dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find((dir / "nothing.yaml").string()), std::string::npos) << r.out;

  std::ofstream(dir / "bad.yaml") << "image_width: 640\nimage_height: 480\n";
  r = run_calib({"--from-ros", (dir / "bad.yaml").string(), (dir / "right.yaml").string(), "--out",
                 (dir / "rig.yaml").string()},
                dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find((dir / "bad.yaml").string() + ": key 'camera_matrix' is missing"),
            std::string::npos)
      << r.out;

  r = run_calib({"--from-ros", (dir / "left.yaml").string(), "--out", (dir / "rig.yaml").string()},
                dir);
  EXPECT_NE(r.exit_code, 0) << "--from-ros with one file was accepted: " << r.out;
  fs::remove_all(dir);
}

}  // namespace
