// ROS camera_info files: rig -> ROS -> rig round trips, a file laid out as ROS's calibrator
// writes it, and strict errors naming the file and key.
#include "model/ros_camera_info.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <regex>
#include <string>

namespace hmc::model {
namespace {

/// A rig with a rotated, slightly vertical/forward baseline and different lenses, so no term
/// of the conversion can cancel by symmetry.
StereoCalibration test_rig() {
  StereoCalibration rig;
  rig.left.width = rig.right.width = 640;
  rig.left.height = rig.right.height = 480;
  rig.left.K << 531.2, 0.0, 321.7, 0.0, 529.8, 243.1, 0.0, 0.0, 1.0;
  rig.right.K << 527.9, 0.0, 316.4, 0.0, 528.6, 238.2, 0.0, 0.0, 1.0;
  rig.left.D = {-0.281, 0.102, 0.0012, -0.0007, -0.021};
  rig.right.D = {-0.275, 0.095, -0.0004, 0.0009, -0.017};
  rig.R = (Eigen::AngleAxisd(0.013, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(-0.008, Eigen::Vector3d::UnitX()) *
           Eigen::AngleAxisd(0.004, Eigen::Vector3d::UnitZ()))
              .toRotationMatrix();
  rig.T = Eigen::Vector3d(-0.1203, 0.0017, -0.0021);
  return rig;
}

std::string error_of(const std::string& text, const std::string& source) {
  try {
    parse_ros_camera_info(text, source);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(RosCameraInfo, RigRoundTripsThroughTheRosFiles) {
  const StereoCalibration rig = test_rig();
  const RosStereoCameraInfo ros = ros_camera_info_from_rig(rig);
  // Through the text, as the files carry it.
  const RosCameraInfo left = parse_ros_camera_info(format_ros_camera_info(ros.left), "left.yaml");
  const RosCameraInfo right =
      parse_ros_camera_info(format_ros_camera_info(ros.right), "right.yaml");
  const StereoCalibration back = rig_from_ros_camera_info(left, right);
  EXPECT_EQ(back.left.width, 640);
  EXPECT_EQ(back.right.height, 480);
  EXPECT_LT((back.left.K - rig.left.K).norm(), 1e-9);
  EXPECT_LT((back.right.K - rig.right.K).norm(), 1e-9);
  ASSERT_EQ(back.left.D.size(), 5u);
  ASSERT_EQ(back.right.D.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_NEAR(back.left.D[i], rig.left.D[i], 1e-9);
    EXPECT_NEAR(back.right.D[i], rig.right.D[i], 1e-9);
  }
  EXPECT_LT((back.R - rig.R).norm(), 1e-9);
  EXPECT_LT((back.T - rig.T).norm(), 1e-6);
  EXPECT_FALSE(back.ptu.has_value());
}

TEST(RosCameraInfo, MatricesAreStereoRectifysWithRosConventions) {
  const StereoCalibration rig = test_rig();
  const RosStereoCameraInfo ros = ros_camera_info_from_rig(rig);
  EXPECT_EQ(ros.left.distortion_model, "plumb_bob");
  EXPECT_EQ(ros.right.camera_name, "stereo_right");
  // The rectified cameras share one focal length and principal point (zero disparity at
  // infinity); only the right one is offset, by Tx = -fx' * baseline.
  EXPECT_DOUBLE_EQ(ros.left.P(0, 0), ros.right.P(0, 0));
  EXPECT_DOUBLE_EQ(ros.left.P(0, 2), ros.right.P(0, 2));
  EXPECT_DOUBLE_EQ(ros.left.P(1, 2), ros.right.P(1, 2));
  EXPECT_EQ(ros.left.P(0, 3), 0.0);
  EXPECT_NEAR(ros.right.P(0, 3), -ros.right.P(0, 0) * rig.baseline(), 1e-9);
  EXPECT_NEAR(ros.right.P(1, 3), 0.0, 1e-9);
  // P projects points of the stereo (rectified left) frame: the right camera's P2 on
  // R1 * X_left gives the pixel its own rectified view K' R2 X_right shows, on the same row as
  // the left camera's, a disparity of fx' * baseline / depth to the left.
  const Eigen::Vector3d X_left(0.31, -0.22, 2.4);
  const Eigen::Vector3d X_right = rig.R * X_left + rig.T;
  const Eigen::Vector3d X_stereo = ros.left.R * X_left;
  const Eigen::Vector3d pl = ros.left.P.leftCols<3>() * X_stereo + ros.left.P.col(3);
  const Eigen::Vector3d pr = ros.right.P.leftCols<3>() * X_stereo + ros.right.P.col(3);
  const Eigen::Vector3d pr_own = ros.right.P.leftCols<3>() * (ros.right.R * X_right);
  EXPECT_NEAR(pr.x() / pr.z(), pr_own.x() / pr_own.z(), 1e-9);
  EXPECT_NEAR(pr.y() / pr.z(), pr_own.y() / pr_own.z(), 1e-9);
  EXPECT_NEAR(pl.y() / pl.z(), pr.y() / pr.z(), 1e-9);
  EXPECT_NEAR(pl.x() / pl.z() - pr.x() / pr.z(), ros.left.P(0, 0) * rig.baseline() / X_stereo.z(),
              1e-9);
  // alpha 0 (ROS's default zoom): the same matrices as OpenCV's own call with those flags.
  cv::Mat K1(3, 3, CV_64F), K2(3, 3, CV_64F), R(3, 3, CV_64F), T(3, 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      K1.at<double>(r, c) = rig.left.K(r, c);
      K2.at<double>(r, c) = rig.right.K(r, c);
      R.at<double>(r, c) = rig.R(r, c);
    }
    T.at<double>(r) = rig.T[r];
  }
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K1, rig.left.D, K2, rig.right.D, cv::Size(640, 480), R, T, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0.0);
  EXPECT_NEAR(P2.at<double>(0, 3), ros.right.P(0, 3), 1e-12);
  EXPECT_NEAR(R2.at<double>(1, 2), ros.right.R(1, 2), 1e-12);
}

TEST(RosCameraInfo, ShortAndRationalDistortionPickTheRosModel) {
  StereoCalibration rig = test_rig();
  rig.left.D = {-0.2, 0.05, 0.0, 0.0};
  rig.right.D = {-0.2, 0.05, 0.001, 0.0, 0.01, 0.1, 0.02, 0.003};
  const RosStereoCameraInfo ros = ros_camera_info_from_rig(rig);
  EXPECT_EQ(ros.left.distortion_model, "plumb_bob");
  ASSERT_EQ(ros.left.D.size(), 5u);  // k3 = 0, as OpenCV reads the four-term list
  EXPECT_EQ(ros.left.D[4], 0.0);
  EXPECT_EQ(ros.right.distortion_model, "rational_polynomial");
  const RosCameraInfo right = parse_ros_camera_info(format_ros_camera_info(ros.right), "r.yaml");
  EXPECT_EQ(right.D, rig.right.D);

  rig.left.D.assign(12, 0.0);
  try {
    ros_camera_info_from_rig(rig);
    FAIL() << "12 coefficients were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("12 distortion coefficients"), std::string::npos)
        << e.what();
  }
  rig = test_rig();
  rig.right.width = 1280;
  EXPECT_THROW(ros_camera_info_from_rig(rig), std::invalid_argument);
}

// Laid out as ROS 2's camera_calibration (calibrator.py, lryaml) writes left.yaml: five decimals
// for K and P (numpy's array2string, rows continued on new lines), eight for R, "%8f" for D.
// The comment lines are what people add by hand; YAML ignores them and so must we.
constexpr const char* kRosLeft = R"(# left camera of the lab head, calibrated 2024-03-12
image_width: 640
image_height: 480
camera_name: narrow_stereo/left
camera_matrix:
  rows: 3
  cols: 3
  data: [534.80719,   0.     , 335.44883,
           0.     , 534.56438, 240.42958,
           0.     ,   0.     ,   1.     ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.274785, -0.018396, 0.001284, -0.000093, 0.421432]
rectification_matrix:
  rows: 3
  cols: 3
  data: [ 0.99979569, -0.00544209,  0.01946698,
          0.00547714,  0.99998347, -0.00174778,
         -0.01945714,  0.00185405,  0.99980897]
projection_matrix:
  rows: 3
  cols: 4
  data: [515.54088,   0.     , 319.01318,   0.     ,
           0.     , 515.54088, 246.3608 ,   0.     ,
           0.     ,   0.     ,   1.     ,   0.     ]
)";

constexpr const char* kRosRight = R"(image_width: 640
image_height: 480
camera_name: narrow_stereo/right
camera_matrix:
  rows: 3
  cols: 3
  data: [537.26251,   0.     , 330.63007,
           0.     , 536.96436, 250.39581,
           0.     ,   0.     ,   1.     ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.277437, 0.001955, 0.001048, 0.000128, 0.290153]
rectification_matrix:
  rows: 3
  cols: 3
  data: [ 0.99977871, -0.01440466,  0.0153311 ,
          0.01437702,  0.99989482,  0.00191133,
         -0.01535702, -0.00169049,  0.99988065]
projection_matrix:
  rows: 3
  cols: 4
  data: [  515.54088,     0.     ,   319.01318, -1725.07221,
             0.     ,   515.54088,   246.3608 ,     0.     ,
             0.     ,     0.     ,     1.     ,     0.     ]
)";

TEST(RosCameraInfo, ParsesAFileAsRosWritesIt) {
  const RosCameraInfo left = parse_ros_camera_info(kRosLeft, "left.yaml");
  EXPECT_EQ(left.source, "left.yaml");
  EXPECT_EQ(left.camera_name, "narrow_stereo/left");
  EXPECT_EQ(left.width, 640);
  EXPECT_EQ(left.height, 480);
  EXPECT_DOUBLE_EQ(left.K(0, 0), 534.80719);
  EXPECT_DOUBLE_EQ(left.K(0, 2), 335.44883);
  EXPECT_DOUBLE_EQ(left.K(1, 1), 534.56438);
  EXPECT_DOUBLE_EQ(left.K(1, 2), 240.42958);
  EXPECT_EQ(left.K(0, 1), 0.0);
  EXPECT_EQ(left.distortion_model, "plumb_bob");
  ASSERT_EQ(left.D.size(), 5u);
  EXPECT_DOUBLE_EQ(left.D[0], -0.274785);
  EXPECT_DOUBLE_EQ(left.D[3], -0.000093);
  EXPECT_DOUBLE_EQ(left.D[4], 0.421432);
  EXPECT_DOUBLE_EQ(left.R(1, 0), 0.00547714);
  EXPECT_DOUBLE_EQ(left.R(2, 2), 0.99980897);
  EXPECT_DOUBLE_EQ(left.P(1, 2), 246.3608);  // numpy's "246.3608 ," with its padding
  EXPECT_EQ(left.P(0, 3), 0.0);

  const RosCameraInfo right = parse_ros_camera_info(kRosRight, "right.yaml");
  EXPECT_DOUBLE_EQ(right.P(0, 3), -1725.07221);
  EXPECT_DOUBLE_EQ(right.R(0, 2), 0.0153311);
  const StereoCalibration rig = rig_from_ros_camera_info(left, right);
  EXPECT_DOUBLE_EQ(rig.right.K(1, 2), 250.39581);
  EXPECT_DOUBLE_EQ(rig.right.D[1], 0.001955);
  // The files were made (by ROS's layout, from cv2.stereoRectify with alpha 0) from
  // R = Rodrigues(0.0037, 0.0041, -0.0089) and T = (-3.3454, 0.0482, -0.0513): the numbers
  // come back to the five to eight decimals the files keep.
  const Eigen::Vector3d om(0.0037, 0.0041, -0.0089);
  const Eigen::Matrix3d R_true = Eigen::AngleAxisd(om.norm(), om.normalized()).toRotationMatrix();
  EXPECT_LT((rig.R - R_true).norm(), 1e-6);
  EXPECT_LT((rig.T - Eigen::Vector3d(-3.3454, 0.0482, -0.0513)).norm(), 1e-4);
  EXPECT_NEAR(rig.baseline(), 1725.07221 / 515.54088, 1e-9);
  EXPECT_LT((rig.R * rig.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // And stereoRectify on the recovered rig gives back the files' matrices.
  const RosStereoCameraInfo again = ros_camera_info_from_rig(rig);
  EXPECT_LT((again.left.R - left.R).norm(), 1e-6);
  EXPECT_LT((again.right.R - right.R).norm(), 1e-6);
  EXPECT_LT((again.right.P - right.P).norm(), 1e-3);
  // The rig is what rig.yaml's reader accepts.
  const StereoCalibration reread =
      parse_stereo_calibration(format_stereo_calibration(rig), "rig.yaml");
  EXPECT_LT((reread.T - rig.T).norm(), 1e-9);
}

TEST(RosCameraInfo, ErrorsNameTheFileAndTheKey) {
  const std::string good = kRosRight;
  const auto expect_error = [&](const std::string& text, const std::string& key,
                                const std::string& words) {
    const std::string e = error_of(text, "/calib/right.yaml");
    EXPECT_NE(e.find("/calib/right.yaml"), std::string::npos) << e;
    EXPECT_NE(e.find("'" + key + "'"), std::string::npos) << e;
    EXPECT_NE(e.find(words), std::string::npos) << e;
  };
  expect_error(std::regex_replace(good, std::regex("image_height: 480\n"), ""), "image_height",
               "is missing");
  expect_error(std::regex_replace(good, std::regex("projection_matrix"), "projecton_matrix"),
               "projecton_matrix", "misspelt");
  expect_error(std::regex_replace(good, std::regex("  cols: 4"), "  cols: 3"), "projection_matrix",
               "is 3x3 (rows x cols) but must be 3x4");
  expect_error(std::regex_replace(good, std::regex(", 0.290153\\]"), "]"),
               "distortion_coefficients.data", "5 numbers");
  expect_error(std::regex_replace(good, std::regex("model: plumb_bob"), "model: equidistant"),
               "distortion_model", "'equidistant'");
  expect_error(std::regex_replace(good, std::regex("536.96436"), "fy"), "camera_matrix.data",
               "numbers only");
  expect_error(std::regex_replace(good, std::regex("0.99989482"), "0.5"), "rectification_matrix",
               "rotation");
  EXPECT_NE(error_of("image_width: [", "x.yaml").find("x.yaml: YAML syntax error"),
            std::string::npos);

  const std::string missing = (std::filesystem::temp_directory_path() / "no_such_ros.yaml");
  try {
    load_ros_camera_info(missing);
    FAIL() << "a missing file was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
}

TEST(RosCameraInfo, PairsThatAreNotOneStereoCalibrationAreRejected) {
  const RosCameraInfo left = parse_ros_camera_info(kRosLeft, "left.yaml");
  const RosCameraInfo right = parse_ros_camera_info(kRosRight, "right.yaml");
  const auto error = [](const RosCameraInfo& l, const RosCameraInfo& r) -> std::string {
    try {
      rig_from_ros_camera_info(l, r);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "(no error)";
  };
  std::string e = error(right, left);
  EXPECT_NE(e.find("right.yaml and left.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("swapped"), std::string::npos) << e;

  e = error(left, left);
  EXPECT_NE(e.find("no baseline"), std::string::npos) << e;

  RosCameraInfo big = right;
  big.width = 1280;
  big.height = 960;
  e = error(left, big);
  EXPECT_NE(e.find("640x480 and 1280x960"), std::string::npos) << e;

  RosCameraInfo other = right;
  other.P(0, 0) = 520.0;
  e = error(left, other);
  EXPECT_NE(e.find("focal lengths differ"), std::string::npos) << e;
}

TEST(RosCameraInfo, SavedFilesReadBack) {
  const auto dir = std::filesystem::temp_directory_path() / "hmc_ros_camera_info_test";
  std::filesystem::create_directories(dir);
  const RosStereoCameraInfo ros = ros_camera_info_from_rig(test_rig());
  save_ros_camera_info(ros.left, dir / "left_camera_info.yaml");
  const RosCameraInfo back = load_ros_camera_info(dir / "left_camera_info.yaml");
  EXPECT_EQ(back.source, (dir / "left_camera_info.yaml").string());
  EXPECT_EQ(back.P, ros.left.P);  // shortest round-trip text: bit-exact
  EXPECT_EQ(back.D, ros.left.D);
  EXPECT_THROW(save_ros_camera_info(ros.left, dir / "no_dir" / "x.yaml"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hmc::model
