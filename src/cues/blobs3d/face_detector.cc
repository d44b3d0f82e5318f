#include "cues/blobs3d/face_detector.h"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace hmc::cues {

FaceDetector::FaceDetector(const FaceDetectorConfig& config) : config_(config) {
  if (!std::filesystem::exists(config_.cascade)) {
    throw std::runtime_error("face cascade '" + config_.cascade +
                             "' does not exist; install the Debian package opencv-data or set "
                             "3d.face.cascade to a haarcascade_frontalface_*.xml file");
  }
  if (!classifier_.load(config_.cascade) || classifier_.empty()) {
    throw std::runtime_error("face cascade '" + config_.cascade +
                             "' is not an OpenCV cascade classifier; point 3d.face.cascade at "
                             "haarcascade_frontalface_default.xml");
  }
  found_.reserve(64);
}

void FaceDetector::detect(const cv::Mat& image, int min_size, int max_size) {
  found_.clear();
  // Equalisation makes the cascade less sensitive to exposure, as in OpenCV's samples.
  cv::equalizeHist(image, equalised_);
  const cv::Size max = max_size > 0 ? cv::Size(max_size, max_size) : cv::Size();
  classifier_.detectMultiScale(equalised_, found_, config_.scale_factor, config_.min_neighbors, 0,
                               cv::Size(min_size, min_size), max);
}

void FaceDetector::process(const cv::Mat& grey, Faces& out) {
  if (grey.empty() || grey.type() != CV_8UC1) {
    throw std::invalid_argument("FaceDetector: expected a non-empty 8-bit grey image");
  }
  out.count = 0;
  detect(grey, config_.min_size_px, config_.max_size_px);
  std::sort(found_.begin(), found_.end(),
            [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  out.count = std::min<int>(Faces::kMaxFaces, static_cast<int>(found_.size()));
  for (int i = 0; i < out.count; ++i) out.boxes[i] = found_[i];
}

void FaceDetector::process_region(const cv::Mat& grey, cv::Rect region, int expected_face_px,
                                  Faces& out) {
  if (grey.empty() || grey.type() != CV_8UC1) {
    throw std::invalid_argument("FaceDetector: expected a non-empty 8-bit grey image");
  }
  region &= cv::Rect(0, 0, grey.cols, grey.rows);
  if (region.width < 8 || region.height < 8 || out.count >= Faces::kMaxFaces) return;
  const double scale = expected_face_px > 0 && expected_face_px < config_.upscale_below_px
                           ? static_cast<double>(config_.upscale_below_px) / expected_face_px
                           : 1.0;
  const cv::Mat roi = grey(region);
  if (scale > 1.0) {
    cv::resize(roi, scaled_, cv::Size(), scale, scale, cv::INTER_LINEAR);
  } else {
    roi.copyTo(scaled_);
  }
  // Faces within a factor two of the expected size, but never below the cascade's window.
  const int expected_scaled = static_cast<int>(expected_face_px * scale);
  detect(scaled_, std::max(20, expected_scaled / 2), 2 * expected_scaled + 24);
  std::sort(found_.begin(), found_.end(),
            [](const cv::Rect& a, const cv::Rect& b) { return a.area() > b.area(); });
  for (const cv::Rect& f : found_) {
    if (out.count >= Faces::kMaxFaces) break;
    out.boxes[out.count++] =
        cv::Rect(region.x + static_cast<int>(f.x / scale), region.y + static_cast<int>(f.y / scale),
                 static_cast<int>(f.width / scale), static_cast<int>(f.height / scale));
  }
}

}  // namespace hmc::cues
