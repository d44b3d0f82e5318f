// Stereo calibration on the real chessboard pairs that opencv-doc ships (the same 13 pairs and
// flags as OpenCV's samples/cpp/stereo_calib.cpp), plus input and outlier handling.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/calib/stereo_calibrator.h"
#include "model/calibration.h"

namespace hmc::drivers {
namespace {
namespace fs = std::filesystem;

const fs::path kOpenCvData = "/usr/share/doc/opencv-doc/examples/data";
// "done with RMS error=0.634..." printed by OpenCV 4.6's stereo_calib on these pairs.
constexpr double kSampleRmsPx = 0.634;

CalibConfig sample_config() {
  CalibConfig config;
  config.board_cols = 9;
  config.board_rows = 6;
  config.square_m = 1.0;  // the sample's unit: one square, so T is in squares
  return config;
}

fs::path make_temp_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("hmc_calib_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Each test runs in its own process under ctest, so the pairs are read once per process and
// the reference calibration is computed only by the tests that look at it.
class OpenCvSamplePairs : public ::testing::Test {
 protected:
  static const std::vector<ImagePair>& sample_pairs() {
    if (!pairs_) {
      pairs_ = std::make_unique<std::vector<ImagePair>>(
          read_image_list(kOpenCvData / "stereo_calib.xml"));
    }
    return *pairs_;
  }
  static const StereoCalibrationResult& joint() {
    if (!joint_) {
      joint_ = std::make_unique<StereoCalibrationResult>(
          calibrate_stereo(sample_pairs(), sample_config()));
    }
    return *joint_;
  }
  static void TearDownTestSuite() {
    joint_.reset();
    pairs_.reset();
  }
  static std::unique_ptr<std::vector<ImagePair>> pairs_;
  static std::unique_ptr<StereoCalibrationResult> joint_;
};
std::unique_ptr<std::vector<ImagePair>> OpenCvSamplePairs::pairs_;
std::unique_ptr<StereoCalibrationResult> OpenCvSamplePairs::joint_;

TEST_F(OpenCvSamplePairs, ListHasThirteenPairsResolvedBesideTheList) {
  ASSERT_EQ(sample_pairs().size(), 13u);
  EXPECT_EQ(sample_pairs().front().left, kOpenCvData / "left01.jpg");
  EXPECT_EQ(sample_pairs().front().right, kOpenCvData / "right01.jpg");
  EXPECT_EQ(sample_pairs().back().right, kOpenCvData / "right14.jpg");
}

// OpenCV 4.6's stereo_calib prints "done with RMS error=0.634..." on these pairs. The
// computation is the same library call on the same corners, so only floating-point noise may
// differ: 0.005 px (under 1%) leaves room for that and catches any change of flags, corner
// refinement or pairing, each of which moves the RMS by several hundredths.
TEST_F(OpenCvSamplePairs, JointModeReproducesOpenCvSampleRmsAndBaseline) {
  EXPECT_EQ(joint().pairs_used(), 13);
  EXPECT_EQ(joint().image_size, cv::Size(640, 480));
  EXPECT_NEAR(joint().rms_px, kSampleRmsPx, 0.005);
  // Baseline in squares; the sample's T is about (-3.33, 0.04, -0.08)... 0.01 squares is 0.3%.
  EXPECT_NEAR(joint().rig.baseline(), 3.34, 0.01);
  // The right camera sits to the right of the left one: x of T is negative (OpenCV convention).
  EXPECT_LT(joint().rig.T.x(), -3.0);
  // Same focal length in both cameras, as the sample's flags demand.
  EXPECT_DOUBLE_EQ(joint().rig.left.K(0, 0), joint().rig.right.K(0, 0));
  EXPECT_DOUBLE_EQ(joint().rig.left.K(1, 1), joint().rig.right.K(1, 1));
  // Rational model: 8 coefficients, tangential zero.
  ASSERT_EQ(joint().rig.left.D.size(), 8u);
  EXPECT_DOUBLE_EQ(joint().rig.left.D[2], 0.0);
  EXPECT_DOUBLE_EQ(joint().rig.left.D[3], 0.0);
  // R is a rotation.
  EXPECT_NEAR((joint().rig.R * joint().rig.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0,
              1e-9);
}

TEST_F(OpenCvSamplePairs, EpipolarAndRectifiedRowErrorsAreSubPixel) {
  // The sample reports an average epipolar error about 0.4 px here; corners sit well within a
  // pixel of their epipolar lines in both images.
  EXPECT_GT(joint().epipolar_px, 0.1);
  EXPECT_LT(joint().epipolar_px, 1.0);
  EXPECT_LT(joint().rectified_row_error_px, 0.5);
  for (const auto& pair : joint().pairs) {
    EXPECT_TRUE(pair.used) << pair.files.left << ": " << pair.problem;
    EXPECT_GT(pair.rms_left_px, 0.0);
    EXPECT_LT(pair.rms_left_px, 2.0);
    EXPECT_LT(pair.epipolar_px, 2.0);
  }
  // left02/right02 is the one pair of this set whose reprojection RMS (1.26 px) is more than
  // twice the median (0.57 px); the others stay below 0.82 px.
  for (std::size_t i = 0; i < joint().pairs.size(); ++i) {
    EXPECT_EQ(joint().pairs[i].outlier, joint().pairs[i].files.left.filename() == "left02.jpg")
        << joint().pairs[i].files.left << " rms " << joint().pairs[i].rms_left_px;
  }
}

TEST_F(OpenCvSamplePairs, RigYamlRoundTripsThroughTheModel) {
  const fs::path dir = make_temp_dir("roundtrip");
  model::save_stereo_calibration(joint().rig, dir / "rig.yaml");
  const model::StereoCalibration loaded = model::load_stereo_calibration(dir / "rig.yaml");
  EXPECT_EQ(loaded.left.width, 640);
  EXPECT_EQ(loaded.right.height, 480);
  EXPECT_NEAR((loaded.left.K - joint().rig.left.K).norm(), 0.0, 1e-6);
  EXPECT_NEAR((loaded.T - joint().rig.T).norm(), 0.0, 1e-9);
  ASSERT_EQ(loaded.right.D.size(), joint().rig.right.D.size());
  fs::remove_all(dir);
}

TEST_F(OpenCvSamplePairs, RectifiedSideBySideAlignsRows) {
  const cv::Mat canvas = rectified_side_by_side(joint(), sample_pairs().front());
  ASSERT_EQ(canvas.cols, 2 * 640);
  ASSERT_EQ(canvas.rows, 480);
  ASSERT_EQ(canvas.type(), CV_8UC3);
  // The board must be found again in both rectified halves, with corresponding corners on the
  // same row within a pixel.
  cv::Mat gray;
  cv::cvtColor(canvas, gray, cv::COLOR_BGR2GRAY);
  const auto left = detect_chessboard(gray(cv::Rect(0, 0, 640, 480)).clone(), sample_config());
  const auto right = detect_chessboard(gray(cv::Rect(640, 0, 640, 480)).clone(), sample_config());
  ASSERT_TRUE(left && right);
  double row_error = 0.0;
  for (std::size_t j = 0; j < left->size(); ++j) {
    row_error += std::fabs((*left)[j].y - (*right)[j].y);
  }
  EXPECT_LT(row_error / static_cast<double>(left->size()), 1.0);
}

TEST_F(OpenCvSamplePairs, PerCameraModeAgreesWithJointMode) {
  CalibConfig config = sample_config();
  config.mode = CalibMode::kPerCamera;
  const StereoCalibrationResult result = calibrate_stereo(sample_pairs(), config);
  EXPECT_EQ(result.pairs_used(), 13);
  EXPECT_LT(result.rms_px, 1.0);
  ASSERT_EQ(result.rig.left.D.size(), 5u);
  // Two estimators of the same rig: baselines within 3%, focal lengths within 3%.
  EXPECT_NEAR(result.rig.baseline(), joint().rig.baseline(), 0.03 * joint().rig.baseline());
  EXPECT_NEAR(result.rig.left.K(0, 0), joint().rig.left.K(0, 0), 0.03 * joint().rig.left.K(0, 0));
}

TEST_F(OpenCvSamplePairs, SwappedPairIsReportedAsOutlierAndCanBeDropped) {
  // A right picture from another moment: the board moved, so this pair cannot fit R, T.
  std::vector<ImagePair> with_one_bad = sample_pairs();
  with_one_bad[2].right = with_one_bad[3].right;
  with_one_bad.erase(with_one_bad.begin() + 3);  // the partner of right04 goes: one broken pair
  CalibConfig config = sample_config();
  config.drop_outliers = true;
  const StereoCalibrationResult result = calibrate_stereo(with_one_bad, config);
  ASSERT_EQ(result.pairs.size(), 12u);
  // Reported with its first-pass error, far above every good pair's, and left out.
  EXPECT_TRUE(result.pairs[2].outlier);
  EXPECT_FALSE(result.pairs[2].used);
  EXPECT_NE(result.pairs[2].problem.find("outlier"), std::string::npos);
  for (std::size_t i = 0; i < result.pairs.size(); ++i) {
    if (i != 2) {
      EXPECT_GT(result.pairs[2].rms_left_px, 2.0 * result.pairs[i].rms_left_px) << i;
    }
  }
  EXPECT_LE(result.pairs_used(), 11);  // the swapped pair, and left02 if still flagged
  EXPECT_GE(result.pairs_used(), 10);
  // Without it the calibration is as good as on the clean set.
  EXPECT_LT(result.rms_px, kSampleRmsPx + 0.05);
}

TEST_F(OpenCvSamplePairs, WrongBoardSizeFailsNamingTheBoardFlag) {
  CalibConfig config = sample_config();
  config.board_cols = 10;  // a 9x6 target may still show an 8x6 sub-board; never 10x7
  config.board_rows = 7;
  config.max_detection_scale = 1;
  const std::vector<ImagePair> three(sample_pairs().begin(), sample_pairs().begin() + 3);
  try {
    calibrate_stereo(three, config);
    FAIL() << "a 10x7 board cannot be found on a 9x6 target";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("--board"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("10x7"), std::string::npos) << e.what();
  }
}

// Right pictures of another size were reported only as "the board was found in both pictures
// of 0 of 3 pairs"; the message now gives the pairs' own problems, with the sizes.
TEST_F(OpenCvSamplePairs, RightPicturesOfAnotherSizeAreNamedWithTheSizes) {
  const fs::path dir = make_temp_dir("sizes");
  std::vector<ImagePair> three(sample_pairs().begin(), sample_pairs().begin() + 3);
  for (ImagePair& p : three) {
    const cv::Mat right = cv::imread(p.right.string());
    ASSERT_FALSE(right.empty()) << p.right;
    cv::Mat bigger;
    cv::resize(right, bigger, cv::Size(), 1.5, 1.5);
    p.right = dir / p.right.filename().replace_extension(".png");
    ASSERT_TRUE(cv::imwrite(p.right.string(), bigger));
  }
  try {
    calibrate_stereo(three, sample_config());
    FAIL() << "pairs of two sizes calibrated";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("(left01.jpg is 640x480 but right01.png is 960x720"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(MonoCalibration, LeftCameraIntrinsicsFromItsPictures) {
  std::vector<fs::path> images;
  for (const auto& pair : read_image_list(kOpenCvData / "stereo_calib.xml")) {
    images.push_back(pair.left);
  }
  images.push_back(kOpenCvData / "no_such_picture.png");
  const MonoCalibrationResult result = calibrate_camera(images, sample_config());
  EXPECT_LT(result.rms_px, 0.5);
  EXPECT_EQ(result.camera.width, 640);
  ASSERT_EQ(result.images.size(), 14u);
  EXPECT_FALSE(result.images.back().used);
  EXPECT_NE(result.images.back().problem.find("no_such_picture.png"), std::string::npos);
  // Principal point near the image centre for this webcam-class camera.
  EXPECT_NEAR(result.camera.K(0, 2), 320.0, 40.0);
  EXPECT_NEAR(result.camera.K(1, 2), 240.0, 40.0);
}

TEST(ImagePairs, DirectoryOfLeftAndRightPictures) {
  const fs::path dir = make_temp_dir("dir");
  for (const char* name : {"left01.jpg", "right01.jpg", "left02.jpg", "right02.jpg"}) {
    fs::create_symlink(kOpenCvData / name, dir / name);
  }
  std::ofstream(dir / "notes.txt") << "not an image";
  const auto pairs = pairs_from_directory(dir);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[1].left.filename(), "left02.jpg");
  EXPECT_EQ(pairs[1].right.filename(), "right02.jpg");

  fs::create_symlink(kOpenCvData / "left03.jpg", dir / "left03.jpg");
  EXPECT_THROW(pairs_from_directory(dir), CalibrationError);
  fs::remove_all(dir);
}

TEST(ImagePairs, GlobsPairInSortedOrderAndNameTheEmptyGlob) {
  const auto pairs = pairs_from_globs((kOpenCvData / "left0*.jpg").string(),
                                      (kOpenCvData / "right0*.jpg").string());
  ASSERT_EQ(pairs.size(), 9u);
  EXPECT_EQ(pairs[8].left.filename(), "left09.jpg");
  try {
    pairs_from_globs("/nonexistent/left*.png", (kOpenCvData / "right0*.jpg").string());
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/left*.png"), std::string::npos);
  }
}

TEST(ImagePairs, BadListsAreNamed) {
  const fs::path dir = make_temp_dir("lists");
  EXPECT_THROW(read_image_list(dir / "missing.xml"), CalibrationError);
  std::ofstream(dir / "odd.xml")
      << "<?xml version=\"1.0\"?>\n<opencv_storage>\n<imagelist>\n"
         "\"left01.jpg\"\n\"right01.jpg\"\n\"left02.jpg\"\n</imagelist>\n</opencv_storage>\n";
  try {
    read_image_list(dir / "odd.xml");
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("odd.xml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("even"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(CalibConfigTest, SquareBoardIsRejectedNamingTheFields) {
  try {
    config::load_string<CalibConfig>("board_cols: 7\nboard_rows: 7\n", "calib.yaml");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("board_cols"), std::string::npos) << e.what();
  }
  EXPECT_THROW(config::load_string<CalibConfig>("square: 0.02\n"), config::ConfigError);
}

}  // namespace
}  // namespace hmc::drivers
