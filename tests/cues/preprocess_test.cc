#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "cues/preprocess/motion_mask.h"
#include "cues/preprocess/preprocessor.h"
#include "cues/preprocess/rectifier.h"
#include "cues/preprocess/white_balance.h"
#include "model/calibration.h"
#include "model/stereo_rig.h"

namespace hmc::cues {
namespace {

cv::Mat cast_image(cv::Vec3b colour) {
  cv::Mat img(240, 320, CV_8UC3, cv::Scalar(colour[0], colour[1], colour[2]));
  // Some structure, scaled with the cast so the mean keeps the cast's ratios.
  for (int y = 0; y < img.rows; y += 20) img.row(y) *= 0.5;
  return img;
}

cv::Scalar mean_bgr(const cv::Mat& img) { return cv::mean(img); }

TEST(WhiteBalance, GreyWorldEqualisesChannelMeans) {
  WhiteBalanceConfig config;
  config.subsample = 1;
  WhiteBalance wb(config);
  cv::Mat img = cast_image({80, 110, 160});
  wb.process(img);
  const cv::Scalar m = mean_bgr(img);
  EXPECT_NEAR(m[0], m[1], 2.0);
  EXPECT_NEAR(m[2], m[1], 2.0);
  // Gains are grey/mean per channel, the grey being the mean of the three channel means.
  const cv::Scalar before = mean_bgr(cast_image({80, 110, 160}));
  const double grey = (before[0] + before[1] + before[2]) / 3.0;
  EXPECT_NEAR(wb.gains()[0], grey / before[0], 1e-3);
  EXPECT_NEAR(wb.gains()[2], grey / before[2], 1e-3);
}

TEST(WhiteBalance, GainsAreSmoothedOverTime) {
  WhiteBalanceConfig config;
  config.subsample = 1;
  config.smoothing = 0.25;
  WhiteBalance wb(config);
  cv::Mat a = cast_image({80, 110, 160});
  const cv::Scalar ma = mean_bgr(a);
  wb.process(a);
  cv::Mat b = cast_image({160, 110, 80});
  const cv::Scalar mb = mean_bgr(b);
  wb.process(b);
  for (int c = 0; c < 3; ++c) {
    const double ga = (ma[0] + ma[1] + ma[2]) / 3.0 / ma[c];
    const double gb = (mb[0] + mb[1] + mb[2]) / 3.0 / mb[c];
    EXPECT_NEAR(wb.gains()[c], 0.75 * ga + 0.25 * gb, 1e-3) << "channel " << c;
  }
}

TEST(WhiteBalance, FixedGainsAndBadInput) {
  WhiteBalanceConfig config;
  config.mode = WhiteBalanceMode::kFixed;
  config.gains = {1.0, 2.0, 0.5};
  WhiteBalance wb(config);
  cv::Mat img(10, 10, CV_8UC3, cv::Scalar(100, 100, 200));
  wb.process(img);
  EXPECT_EQ(img.at<cv::Vec3b>(3, 3), cv::Vec3b(100, 200, 100));
  cv::Mat empty;
  EXPECT_THROW(wb.process(empty), std::invalid_argument);
  cv::Mat grey(10, 10, CV_8UC1);
  EXPECT_THROW(wb.process(grey), std::invalid_argument);
}

TEST(WhiteBalance, ConfigIsStrict) {
  EXPECT_NO_THROW(config::load_string<WhiteBalanceConfig>("mode: fixed\ngains: [1, 1, 1]\n"));
  EXPECT_THROW(config::load_string<WhiteBalanceConfig>("mode: gray_world\n"), config::ConfigError);
  EXPECT_THROW(config::load_string<WhiteBalanceConfig>("smoothness: 0.2\n"), config::ConfigError);
}

TEST(Rectifier, DotLandsWhereUndistortPointsPutsIt) {
  const model::StereoCalibration calib = model::default_stereo_calibration();
  const model::StereoRig rig(calib, cv::Size(320, 240));
  const Rectifier rectifier(rig);
  const std::vector<cv::Point2f> native{{100.5f, 80.5f}, {540.5f, 400.5f}, {320.5f, 240.5f}};
  for (int camera = 0; camera < 2; ++camera) {
    const model::CameraCalibration& cam = camera == 0 ? calib.left : calib.right;
    cv::Mat K(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = cam.K(r, c);
    }
    std::vector<cv::Point2f> expected;
    for (std::size_t i = 0; i < native.size(); ++i) {
      cv::Mat img(480, 640, CV_8UC3, cv::Scalar::all(0));
      cv::circle(img, cv::Point(static_cast<int>(native[i].x), static_cast<int>(native[i].y)), 4,
                 cv::Scalar::all(255), cv::FILLED);
      cv::Mat out;
      if (camera == 0) {
        rectifier.process_left(img, out);
      } else {
        rectifier.process_right(img, out);
      }
      ASSERT_EQ(out.size(), cv::Size(320, 240));
      cv::Mat grey;
      cv::cvtColor(out, grey, cv::COLOR_BGR2GRAY);
      const cv::Moments m = cv::moments(grey);
      ASSERT_GT(m.m00, 0.0);
      // The dot's centre is at pixel index + 0.5 in the native image, and OpenCV's pixel
      // centres are integers: compare with the undistorted centre, not the corner.
      std::vector<cv::Point2f> centre{
          {static_cast<int>(native[i].x) + 0.0f, static_cast<int>(native[i].y) + 0.0f}};
      cv::undistortPoints(centre, expected, K, cv::Mat(cam.D), camera == 0 ? rig.R1() : rig.R2(),
                          camera == 0 ? rig.P1() : rig.P2());
      EXPECT_NEAR(m.m10 / m.m00, expected[0].x, 0.5) << "camera " << camera << " dot " << i;
      EXPECT_NEAR(m.m01 / m.m00, expected[0].y, 0.5) << "camera " << camera << " dot " << i;
    }
  }
}

TEST(Preprocessor, ProducesProcessingSizeAndRejectsBadFrames) {
  const model::StereoRig rig(model::default_stereo_calibration(), cv::Size(320, 240));
  Preprocessor pre(rig);
  StereoFrame in;
  in.seq = 7;
  in.t_left_ns = 123;
  in.left = cv::Mat(480, 640, CV_8UC3, cv::Scalar(60, 120, 180));
  in.right = in.left.clone();
  PreprocessedFrame out;
  pre.process(in, out);
  EXPECT_EQ(out.seq, 7u);
  EXPECT_EQ(out.t_left_ns, 123);
  EXPECT_EQ(out.left.size(), cv::Size(320, 240));
  EXPECT_NO_THROW(check_preprocessed(out, "test", cv::Size(320, 240)));
  EXPECT_TRUE(out.T_W_C.isApprox(rig.T_W_C(0.0, 0.0)));
  // The buffers are reused frame after frame.
  const uchar* data = out.left.data;
  pre.process(in, out);
  EXPECT_EQ(out.left.data, data);
  cv::Mat expected_grey;
  cv::cvtColor(out.left, expected_grey, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::norm(expected_grey, out.grey_left, cv::NORM_INF), 0.0);

  StereoFrame wrong = in;
  wrong.right = cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0));
  try {
    pre.process(wrong, out);
    FAIL() << "wrong size accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("right"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rig.yaml"), std::string::npos) << e.what();
  }
  StereoFrame empty = in;
  empty.left = cv::Mat();
  EXPECT_THROW(pre.process(empty, out), std::invalid_argument);
  EXPECT_THROW(check_preprocessed(out, "test", cv::Size(640, 480)), std::invalid_argument);
}

TEST(Preprocessor, MonoCamerasBecomeBgrWithReusedBuffers) {
  const model::StereoRig rig(model::default_stereo_calibration(), cv::Size(320, 240));
  Preprocessor pre(rig);
  StereoFrame in;
  in.left = cv::Mat(480, 640, CV_8UC1, cv::Scalar(90));
  in.right = in.left.clone();
  PreprocessedFrame out;
  pre.process(in, out);
  ASSERT_EQ(out.left.type(), CV_8UC3);
  const uchar* data = out.right.data;
  pre.process(in, out);
  EXPECT_EQ(out.right.data, data);
  // Grey in, grey out: the centre pixel keeps its level in all three channels.
  const cv::Vec3b centre = out.left.at<cv::Vec3b>(120, 160);
  EXPECT_EQ(centre[0], centre[2]);
  EXPECT_NEAR(centre[1], 90, 1);
}

TEST(MotionMask, RemembersMotionForMemorySeconds) {
  MotionMaskConfig config;
  config.memory_s = 2.0;
  config.dilate_px = 0;
  MotionMask motion(config);
  cv::Mat frame(60, 80, CV_8UC1, cv::Scalar(100));
  cv::Mat mask;
  motion.process(frame, 0, mask);
  EXPECT_EQ(cv::countNonZero(mask), 60 * 80) << "first frame: everything may move";
  cv::Mat moved = frame.clone();
  moved(cv::Rect(10, 10, 10, 10)).setTo(200);
  motion.process(moved, 1'000'000'000, mask);  // the square appears at t = 1 s
  motion.process(moved, 1'500'000'000, mask);  // and stays still
  EXPECT_EQ(mask.at<uint8_t>(15, 15), 255);
  motion.process(moved, 2'900'000'000, mask);  // 1.9 s after it moved: remembered
  EXPECT_EQ(mask.at<uint8_t>(15, 15), 255);
  EXPECT_EQ(mask.at<uint8_t>(40, 60), 0) << "static since the first frame, 2.9 s ago";
  motion.process(moved, 3'200'000'000, mask);  // 2.2 s: forgotten
  EXPECT_EQ(mask.at<uint8_t>(15, 15), 0);
  cv::Mat colour(60, 80, CV_8UC3);
  EXPECT_THROW(motion.process(colour, 0, mask), std::invalid_argument);
}

// With first_frame_motion_s shorter than the memory, a pixel that never changed stops counting
// as moving once that time has passed, not only after memory_s.
TEST(MotionMask, FirstFrameCountsAsMotionForItsOwnTime) {
  MotionMaskConfig config;
  config.memory_s = 2.0;
  config.dilate_px = 0;
  config.first_frame_motion_s = 0.3;
  MotionMask motion(config);
  const cv::Mat frame(60, 80, CV_8UC1, cv::Scalar(100));
  cv::Mat mask;
  motion.process(frame, 0, mask);
  EXPECT_EQ(cv::countNonZero(mask), 60 * 80);
  motion.process(frame, 200'000'000, mask);
  EXPECT_EQ(cv::countNonZero(mask), 60 * 80) << "0.2 s: still within first_frame_motion_s";
  cv::Mat moved = frame.clone();
  moved(cv::Rect(10, 10, 10, 10)).setTo(200);
  motion.process(moved, 500'000'000, mask);
  EXPECT_EQ(mask.at<uint8_t>(15, 15), 255) << "moved now";
  EXPECT_EQ(mask.at<uint8_t>(40, 60), 0) << "never moved, 0.5 s > 0.3 s";
}

}  // namespace
}  // namespace hmc::cues
