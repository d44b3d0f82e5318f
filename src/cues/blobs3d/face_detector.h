// Viola-Jones frontal face detection (OpenCV CascadeClassifier) on the processed left grey
// image; labels the head among the skin blobs of cue `3d` and seeds re-initialisation.
// Thread-safety: a FaceDetector holds the classifier and scratch and is used by one thread at
// a time (CascadeClassifier::detectMultiScale is not reentrant on one instance).
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>
#include <string>
#include <vector>

#include "core/config.h"

namespace hmc::cues {

struct FaceDetectorConfig {
  /// Cascade file (Debian package opencv-data ships it).
  std::string cascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
  /// Scale step between pyramid levels, unitless (> 1).
  double scale_factor = 1.1;
  /// Neighbouring detections needed to keep a face, count.
  int min_neighbors = 3;
  /// Smallest face of a whole-image search, px. The cascade's window is 24 px, and a 0.16 m
  /// face at 2 m is ~22 px at 320x240 with a 60 degree field, so farther faces are found only
  /// by the upscaled region search (process_region).
  int min_size_px = 24;
  /// Largest face searched, px (0 = no limit).
  int max_size_px = 0;
  /// In region searches, regions whose expected face is smaller than this are upscaled so the
  /// face fills at least the cascade's 24 px window plus margin, px.
  int upscale_below_px = 40;

  template <typename Archive>
  void serialize(Archive& a) {
    a("cascade", cascade);
    a("scale_factor", scale_factor, config::Range{1.01, 2.0});
    a("min_neighbors", min_neighbors, config::Range{0, 50});
    a("min_size_px", min_size_px, config::Range{4, 2000});
    a("max_size_px", max_size_px, config::Range{0, 4000});
    a("upscale_below_px", upscale_below_px, config::Range{0, 1000});
  }
};

/// Up to kMaxFaces faces, largest first.
struct Faces {
  static constexpr int kMaxFaces = 4;
  std::array<cv::Rect, kMaxFaces> boxes{};  ///< px, processed left image
  int count = 0;
};

class FaceDetector {
 public:
  /// Loads the cascade. Throws std::runtime_error naming the file if it is missing or not a
  /// cascade (install opencv-data, or set 3d.face.cascade).
  explicit FaceDetector(const FaceDetectorConfig& config = {});

  /// Detects faces in an 8-bit grey image. Throws std::invalid_argument for an empty or
  /// non-grey image. OpenCV allocates internally per call (its pyramid); our output does not.
  void process(const cv::Mat& grey, Faces& out);

  /// Searches only `region` of `grey` for a face about `expected_face_px` wide, upscaling the
  /// region when that is below upscale_below_px (so distant faces at 320x240 are found), and
  /// appends what it finds (full-image coordinates) to `out`. Far cheaper than process() when
  /// gated by skin blobs. Throws like process().
  void process_region(const cv::Mat& grey, cv::Rect region, int expected_face_px, Faces& out);

 private:
  void detect(const cv::Mat& image, int min_size, int max_size);

  FaceDetectorConfig config_;
  cv::CascadeClassifier classifier_;
  cv::Mat equalised_;
  cv::Mat scaled_;
  std::vector<cv::Rect> found_;
};

}  // namespace hmc::cues
