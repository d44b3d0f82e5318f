#include "model/calibration.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>

namespace hmc::model {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_stereo_calibration(text, "rig.yaml");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

const char* kRig = R"(
left:  {width: 640, height: 480, K: [500, 0, 320, 0, 500, 240, 0, 0, 1], D: [0.1, 0, 0, 0, 0]}
right: {width: 640, height: 480, K: [500, 0, 320, 0, 500, 240, 0, 0, 1], D: [],
        source: {kind: gige, serial: "RIGHT01"}}
R: [1, 0, 0, 0, 1, 0, 0, 0, 1]
T: [-0.12, 0, 0]
sync: {mode: timestamp, tolerance_ms: 5}
)";

TEST(Calibration, ParsesAndRoundTrips) {
  StereoCalibration c = parse_stereo_calibration(kRig, "rig.yaml");
  EXPECT_EQ(c.left.width, 640);
  EXPECT_DOUBLE_EQ(c.left.K(0, 0), 500);
  EXPECT_DOUBLE_EQ(c.left.D[0], 0.1);
  EXPECT_TRUE(c.right.D.empty());
  EXPECT_NEAR(c.baseline(), 0.12, 1e-12);
  EXPECT_FALSE(c.ptu.has_value());
  EXPECT_FALSE(c.floor.has_value());
  c.floor = FloorPlane{Eigen::Vector3d(0, 1.3, 0.5), Eigen::Vector3d(0, -1, 0)};
  PtuMount m;
  m.T_W_base.translation() = Eigen::Vector3d(0, -1.2, 0);
  m.T_tilt_cam.translation() = Eigen::Vector3d(0.06, -0.05, 0.02);
  c.ptu = m;
  const auto dir = std::filesystem::temp_directory_path() / "hmc_calib_test";
  std::filesystem::create_directories(dir);
  save_stereo_calibration(c, dir / "rig.yaml");
  const StereoCalibration back = load_stereo_calibration(dir / "rig.yaml");
  EXPECT_TRUE(back.left.K.isApprox(c.left.K));
  EXPECT_EQ(back.left.D, c.left.D);
  EXPECT_TRUE(back.T.isApprox(c.T));
  ASSERT_TRUE(back.ptu.has_value());
  EXPECT_TRUE(back.ptu->T_tilt_cam.translation().isApprox(m.T_tilt_cam.translation()));
  ASSERT_TRUE(back.floor.has_value());
  EXPECT_TRUE(back.floor->point_W.isApprox(c.floor->point_W));
  EXPECT_TRUE(back.floor->up_W.isApprox(c.floor->up_W));
}

// rig.yaml's floor: a point and the upward normal in W, normalised on reading; heights are
// measured along it.
TEST(Calibration, FloorIsReadNormalisedAndMeasuresHeights) {
  const StereoCalibration c = parse_stereo_calibration(
      std::string(kRig) + "floor: {point: [0, 1.2, 0], up: [0, -2, 0]}\n", "rig.yaml");
  ASSERT_TRUE(c.floor.has_value());
  EXPECT_TRUE(c.floor->up_W.isApprox(Eigen::Vector3d(0, -1, 0)));
  EXPECT_NEAR(c.floor->height_of(Eigen::Vector3d(0.4, 0.2, 3.0)), 1.0, 1e-12);
  EXPECT_NEAR(c.floor->height_of(Eigen::Vector3d(0, 1.5, 0)), -0.3, 1e-12);
  EXPECT_NE(error_of(std::string(kRig) + "floor: {point: [0, 1.2, 0], up: [0, 0, 0]}\n")
                .find("'floor.up'"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kRig) + "floor: {point: [0, 1.2, 0], normal: [0, -1, 0]}\n")
                .find("'floor.normal' is not a known key"),
            std::string::npos);
  EXPECT_NE(
      error_of(std::string(kRig) + "floor: {up: [0, -1, 0]}\n").find("'floor.point' is missing"),
      std::string::npos);
}

TEST(Calibration, ErrorsNameFileAndKey) {
  EXPECT_NE(error_of("left: {width: 640}").find("'left.height' is missing"), std::string::npos);
  std::string text = kRig;
  EXPECT_NE(error_of(text + "Tx: 1\n").find("'Tx' is not a known key"), std::string::npos);
  EXPECT_NE(error_of(text.replace(text.find("T: [-0.12, 0, 0]"), 16, "T: [0, 0, 0]"))
                .find("zero baseline"),
            std::string::npos);
  std::string rot = kRig;
  rot.replace(rot.find("R: [1, 0, 0"), 11, "R: [2, 0, 0");
  EXPECT_NE(error_of(rot).find("rotation matrix"), std::string::npos);
  EXPECT_NE(error_of(std::string(kRig) + "ptu: {T_W_bsae: {R: [1,0,0,0,1,0,0,0,1], T: [0,0,0]}}")
                .find("ptu.T_W_bsae"),
            std::string::npos);
  EXPECT_NE(error_of("left: [").find("rig.yaml"), std::string::npos);
  try {
    load_stereo_calibration("/nonexistent/rig.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rig.yaml"), std::string::npos);
  }
}

// A distortion of 1e30 folds the image onto a point; nothing else would say so.
TEST(Calibration, DistortionNoLensHasIsNamed) {
  std::string text = kRig;
  text.replace(text.find("D: [0.1, 0, 0, 0, 0]"), 20, "D: [1e30, 0, 0, 0, 0]");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("rig.yaml: key 'left.D'"), std::string::npos) << e;
  EXPECT_NE(e.find("not a lens"), std::string::npos) << e;
}

TEST(Calibration, ShippedRigsLoad) {
  const auto dir = std::filesystem::path(HMC_SOURCE_DIR) / "config/rigs";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    const StereoCalibration c = load_stereo_calibration(entry.path());
    EXPECT_GT(c.baseline(), 0.01) << entry.path();
    if (c.floor) {
      // A head on a robot looks at people from above their hips and below their heads' tops.
      EXPECT_GT(c.floor->height_of(Eigen::Vector3d::Zero()), 0.8) << entry.path();
      EXPECT_LT(c.floor->height_of(Eigen::Vector3d::Zero()), 2.2) << entry.path();
    }
    ++n;
  }
  EXPECT_GE(n, 1);
}

// A centred region of interest: the same rays land (W-H)/2 pixels further up and left.
TEST(Calibration, CentralCropKeepsTheRaysOfTheWindow) {
  const StereoCalibration full = default_stereo_calibration();
  const StereoCalibration crop = central_crop(full, 320, 240);
  for (const auto& [f, c] : {std::pair{full.left, crop.left}, std::pair{full.right, crop.right}}) {
    EXPECT_EQ(c.width, 320);
    EXPECT_EQ(c.height, 240);
    const Eigen::Vector3d ray(0.1, -0.05, 1.0);
    const Eigen::Vector3d p_full = f.K * ray, p_crop = c.K * ray;
    EXPECT_NEAR(p_crop.x() / p_crop.z(), p_full.x() / p_full.z() - 160.0, 1e-9);
    EXPECT_NEAR(p_crop.y() / p_crop.z(), p_full.y() / p_full.z() - 120.0, 1e-9);
    EXPECT_EQ(c.D, f.D);
  }
  EXPECT_EQ(crop.T, full.T);
  try {
    central_crop(full, 800, 240);
    ADD_FAILURE() << "a window wider than the image was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("640x480 camera to 800x240"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hmc::model
