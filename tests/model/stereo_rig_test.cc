#include "model/stereo_rig.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "model/body_model.h"

namespace hmc::model {
namespace {

cv::Mat K_of(const CameraCalibration& c) {
  cv::Mat K(3, 3, CV_64F);
  for (int i = 0; i < 9; ++i) K.at<double>(i / 3, i % 3) = c.K(i / 3, i % 3);
  return K;
}

// A W point seen by the physical (distorted) cameras, through OpenCV's own projection and
// undistortion into the rectified processed image, lands where the rig says.
TEST(StereoRig, ProjectionMatchesOpenCvChain) {
  const StereoCalibration calib = default_stereo_calibration();
  const StereoRig rig(calib, cv::Size(320, 240));
  const Eigen::Isometry3d T_C_W = rig.T_W_C(0, 0).inverse();
  const std::vector<cv::Point3d> points{{0.3, -0.2, 2.0}, {-0.6, 0.4, 3.5}, {0.05, 0.0, 1.2}};
  // Left camera: W is the unrectified left camera frame.
  std::vector<cv::Point2d> raw_left, raw_right;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K_of(calib.left),
                    cv::Mat(calib.left.D), raw_left);
  cv::Mat R_cv(3, 3, CV_64F);
  for (int i = 0; i < 9; ++i) R_cv.at<double>(i / 3, i % 3) = calib.R(i / 3, i % 3);
  cv::Vec3d rvec;
  cv::Rodrigues(R_cv, rvec);
  cv::projectPoints(points, rvec, cv::Vec3d(calib.T.x(), calib.T.y(), calib.T.z()),
                    K_of(calib.right), cv::Mat(calib.right.D), raw_right);
  std::vector<cv::Point2d> rect_left, rect_right;
  cv::undistortPoints(raw_left, rect_left, K_of(calib.left), cv::Mat(calib.left.D), rig.R1(),
                      rig.P1());
  cv::undistortPoints(raw_right, rect_right, K_of(calib.right), cv::Mat(calib.right.D), rig.R2(),
                      rig.P2());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p_C = T_C_W * Eigen::Vector3d(points[i].x, points[i].y, points[i].z);
    const Eigen::Vector2d l = rig.project_left(p_C);
    const Eigen::Vector2d r = rig.project_right(p_C);
    EXPECT_NEAR(l.x(), rect_left[i].x, 1e-3) << i;
    EXPECT_NEAR(l.y(), rect_left[i].y, 1e-3) << i;
    EXPECT_NEAR(r.x(), rect_right[i].x, 1e-3) << i;
    EXPECT_NEAR(r.y(), rect_right[i].y, 1e-3) << i;
    // Rectified: same row in both images.
    EXPECT_NEAR(rect_left[i].y, rect_right[i].y, 1e-3) << i;
    const Eigen::Vector3d back = rig.triangulate(l, r);
    EXPECT_LT((back - p_C).norm(), 1e-9) << i;
  }
  EXPECT_NEAR(rig.baseline_m(), calib.baseline(), 1e-6);
  EXPECT_NEAR(rig.fx(), calib.left.K(0, 0) / 2, 0.05 * calib.left.K(0, 0));
}

TEST(StereoRig, PanTiltTurnTheViewAndWStaysPut) {
  StereoCalibration calib = default_stereo_calibration();
  PtuMount mount;
  mount.T_W_base.translation() = Eigen::Vector3d(0.0, -1.3, 0.0);
  calib.ptu = mount;
  const StereoRig rig(calib, cv::Size(320, 240));
  const Eigen::Vector3d target_W(1.0, -1.3, 3.0);  // ahead and to the right, at head height
  const auto u_of = [&](double pan, double tilt) {
    return rig.project_left(rig.T_W_C(pan, tilt).inverse() * target_W);
  };
  // Panning right brings the point towards the image centre; tilting up moves it down.
  EXPECT_LT(std::abs(u_of(std::atan2(1.0, 3.0), 0).x() - rig.cx()), 3.0);
  EXPECT_GT(u_of(0, 0.2).y(), u_of(0, 0).y() + 10);
  // The camera centre moves with the mount, not with the point.
  EXPECT_NEAR(rig.T_W_C(0.5, 0.1).translation().y(), -1.3, 1e-9);
}

TEST(StereoRig, RejectsDegenerateRigs) {
  StereoCalibration calib = default_stereo_calibration();
  EXPECT_THROW(StereoRig(calib, cv::Size(0, 240)), std::invalid_argument);
  StereoCalibration vertical = calib;
  vertical.T = Eigen::Vector3d(0.0, -0.12, 0.0);
  EXPECT_THROW(StereoRig(vertical, cv::Size(320, 240)), std::invalid_argument);
  StereoCalibration sizes = calib;
  sizes.right.width = 320;
  EXPECT_THROW(StereoRig(sizes, cv::Size(320, 240)), std::invalid_argument);
}

}  // namespace
}  // namespace hmc::model
