// Configuration of the chessboard stereo calibration (tools/hmc-calib, drivers/calib).
#pragma once

#include <array>

#include "core/config.h"

namespace hmc::drivers {

/// How the intrinsics are estimated.
enum class CalibMode {
  /// Intrinsics and extrinsics in one stereoCalibrate, with the flags of OpenCV's
  /// samples/cpp/stereo_calib.cpp (same focal length, fixed aspect ratio, no tangential
  /// distortion, rational model with k3..k5 fixed).
  kJoint,
  /// Each camera on its own (calibrateCamera, plumb-bob k1 k2 p1 p2 k3), then only R, T.
  kPerCamera,
};
inline constexpr std::array<config::EnumName<CalibMode>, 2> kCalibModeNames{{
    {"joint", CalibMode::kJoint},
    {"per_camera", CalibMode::kPerCamera},
}};

struct CalibConfig {
  /// Inner corners along a chessboard row (count); OpenCV's sample board has 9.
  int board_cols = 9;
  /// Inner corners along a chessboard column (count); OpenCV's sample board has 6.
  int board_rows = 6;
  /// Side of one chessboard square, m; T in rig.yaml comes out in this unit.
  double square_m = 0.025;
  /// Estimation of the intrinsics: joint or per_camera.
  CalibMode mode = CalibMode::kJoint;
  /// Largest integer upscale tried when the board is not found at full size (factor).
  int max_detection_scale = 2;
  /// Half side of cornerSubPix's search window, px (5 gives OpenCV's 11x11).
  int subpix_half_window_px = 5;
  /// Iterations of cornerSubPix per corner (count).
  int subpix_max_iterations = 30;
  /// cornerSubPix stops when a corner moves less than this, px.
  double subpix_epsilon_px = 0.01;
  /// Levenberg-Marquardt iterations of the calibration (count).
  int solver_max_iterations = 100;
  /// Relative change that ends the calibration (unitless).
  double solver_epsilon = 1e-5;
  /// A pair is an outlier when its reprojection RMS exceeds this many times the median, and
  /// also `outlier_min_px` (unitless).
  double outlier_factor = 2.0;
  /// Reprojection RMS below which a pair is never an outlier, px.
  double outlier_min_px = 0.5;
  /// Calibrate again without the outlier pairs (they are reported either way).
  bool drop_outliers = false;

  template <typename Archive>
  void serialize(Archive& a) {
    a("board_cols", board_cols, config::Range{2, 100});
    a("board_rows", board_rows, config::Range{2, 100});
    a("square_m", square_m, config::Range{1e-4, 10.0});
    a("mode", mode, kCalibModeNames);
    a("max_detection_scale", max_detection_scale, config::Range{1, 4});
    a("subpix_half_window_px", subpix_half_window_px, config::Range{1, 50});
    a("subpix_max_iterations", subpix_max_iterations, config::Range{1, 1000});
    a("subpix_epsilon_px", subpix_epsilon_px, config::Range{1e-6, 1.0});
    a("solver_max_iterations", solver_max_iterations, config::Range{1, 10000});
    a("solver_epsilon", solver_epsilon, config::Range{1e-15, 1.0});
    a("outlier_factor", outlier_factor, config::Range{1.0, 100.0});
    a("outlier_min_px", outlier_min_px, config::Range{0.0, 100.0});
    a("drop_outliers", drop_outliers);
  }
  void validate() const {
    if (board_cols == board_rows) {
      // A square board is ambiguous under a 90 degree turn; corner order could flip between
      // the two cameras.
      throw config::ConfigError(
          "board_cols and board_rows must differ (a square board's corner "
          "order is ambiguous); use e.g. 9x6");
    }
  }
};

}  // namespace hmc::drivers
