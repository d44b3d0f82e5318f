// Chessboard calibration of one camera or a stereo pair into the rig.yaml model
// (model/calibration.h). Corners are found at full size or upscaled, refined with cornerSubPix,
// and every picture or pair gets its own reprojection error so bad ones can be reported.
// Units: pixels for image errors, the unit of CalibConfig::square_m (metres) for T.
// Thread-safety: reentrant functions; nothing is shared between calls.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "drivers/calib/calib_config.h"
#include "drivers/calib/image_pairs.h"
#include "model/calibration.h"

namespace hmc::drivers {

/// Finds the board's inner corners in a grayscale image, row by row as OpenCV orders them,
/// refined to sub-pixel precision; nullopt when the whole board is not visible.
std::optional<std::vector<cv::Point2f>> detect_chessboard(const cv::Mat& gray,
                                                          const CalibConfig& config);

/// One picture of a single-camera calibration.
struct ImageReport {
  std::filesystem::path file;
  bool used = false;     ///< the board was found and the picture entered the calibration
  std::string problem;   ///< why it was not used; empty when used
  double rms_px = 0.0;   ///< reprojection RMS of this picture's corners, px
  bool outlier = false;  ///< rms_px is far above the median (see CalibConfig)
};

struct MonoCalibrationResult {
  model::CameraCalibration camera;  ///< plumb-bob model: D = k1 k2 p1 p2 k3
  double rms_px = 0.0;              ///< RMS reprojection error over all used corners, px
  std::vector<ImageReport> images;
};

/// Intrinsics of one camera from pictures of the board. Throws CalibrationError when fewer
/// than three pictures show the board or they differ in size.
MonoCalibrationResult calibrate_camera(const std::vector<std::filesystem::path>& images,
                                       const CalibConfig& config);

/// One left/right pair of a stereo calibration.
struct PairReport {
  ImagePair files;
  bool detected = false;  ///< the board was found in both pictures
  bool used = false;      ///< the pair entered the final calibration
  std::string problem;    ///< why it was not used; empty when used
  /// Reprojection RMS in the left picture, px; for a dropped outlier, from the first pass.
  double rms_left_px = 0.0;
  double rms_right_px = 0.0;
  double epipolar_px = 0.0;  ///< mean distance of corners to their epipolar lines, left + right, px
  bool outlier = false;      ///< far above the median reprojection error (see CalibConfig)
};

struct StereoCalibrationResult {
  model::StereoCalibration rig;  ///< T in the unit of square_m
  cv::Size image_size;
  double rms_px = 0.0;       ///< stereoCalibrate's RMS reprojection error over both cameras, px
  double epipolar_px = 0.0;  ///< mean epipolar error over all used corners (as OpenCV's sample), px
  /// Mean |y_left - y_right| of corresponding corners after rectification, px.
  double rectified_row_error_px = 0.0;
  std::vector<PairReport> pairs;
  /// Rectification (stereoRectify, zero disparity at infinity, alpha 1) for pictures and checks.
  cv::Mat R1, R2, P1, P2;

  int pairs_used() const;
};

/// Stereo calibration from chessboard pairs, with the intrinsics estimated as config.mode says.
/// Throws CalibrationError when fewer than three pairs show the board in both pictures.
StereoCalibrationResult calibrate_stereo(const std::vector<ImagePair>& pairs,
                                         const CalibConfig& config);

/// The pair rectified with `result`, side by side (left | right), with horizontal lines every
/// 16 rows: features must sit on the same line in both halves. BGR, 8 bit.
cv::Mat rectified_side_by_side(const StereoCalibrationResult& result, const ImagePair& pair);

}  // namespace hmc::drivers
