#include "cues/preprocess/rectifier.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace hmc::cues {
namespace {

cv::Mat to_cv(const Eigen::Matrix3d& K) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = K(r, c);
  }
  return m;
}

std::string size_text(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

}  // namespace

Rectifier::Rectifier(const model::StereoRig& rig) : size_(rig.processing_size()) {
  const model::StereoCalibration& calib = rig.calibration();
  const model::CameraCalibration* cams[2] = {&calib.left, &calib.right};
  const cv::Mat* R[2] = {&rig.R1(), &rig.R2()};
  const cv::Mat* P[2] = {&rig.P1(), &rig.P2()};
  for (int i = 0; i < 2; ++i) {
    native_[i] = cv::Size(cams[i]->width, cams[i]->height);
    if (native_[i].width <= 0 || native_[i].height <= 0 || size_.width <= 0 || size_.height <= 0) {
      throw std::invalid_argument("Rectifier: calibration or processing size is empty; check " +
                                  std::string(i == 0 ? "left" : "right") +
                                  ".width/height in rig.yaml");
    }
    const cv::Mat D = cams[i]->D.empty() ? cv::Mat() : cv::Mat(cams[i]->D, true);
    cv::initUndistortRectifyMap(to_cv(cams[i]->K), D, *R[i], *P[i], size_, CV_16SC2, map1_[i],
                                map2_[i]);
  }
}

void Rectifier::remap(const cv::Mat& in, cv::Mat& out, int camera, cv::Mat* grey_scratch) const {
  if (camera != 0 && camera != 1) {
    throw std::invalid_argument("Rectifier: camera must be 0 (left) or 1 (right)");
  }
  const char* name = camera == 0 ? "left" : "right";
  if (in.empty()) {
    throw std::invalid_argument(std::string("Rectifier: the ") + name +
                                " image is empty; check the camera or recording");
  }
  if (in.size() != native_[camera]) {
    throw std::invalid_argument(std::string("Rectifier: the ") + name + " image is " +
                                size_text(in.size()) + " but rig.yaml says " +
                                size_text(native_[camera]) +
                                "; use the rig file that matches this camera or recording");
  }
  if (in.type() == CV_8UC3) {
    cv::remap(in, out, map1_[camera], map2_[camera], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  } else if (in.type() == CV_8UC1) {
    // Mono cameras: remap the grey image, then replicate it so every cue sees BGR. Without a
    // caller scratch this path allocates a temporary per frame.
    cv::Mat local;
    cv::Mat& grey = grey_scratch ? *grey_scratch : local;
    cv::remap(in, grey, map1_[camera], map2_[camera], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  } else {
    throw std::invalid_argument(std::string("Rectifier: the ") + name +
                                " image must be 8-bit BGR or 8-bit grey (OpenCV type " +
                                std::to_string(in.type()) + " given)");
  }
}

}  // namespace hmc::cues
