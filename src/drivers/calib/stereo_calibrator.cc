#include "drivers/calib/stereo_calibrator.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hmc::drivers {
namespace fs = std::filesystem;

namespace {

constexpr int kMinViews = 3;
constexpr std::size_t kPlumbBobCoefficients = 5;  // k1 k2 p1 p2 k3
constexpr std::size_t kRationalCoefficients = 8;  // k1 k2 p1 p2 k3 k4 k5 k6

cv::Size board_size(const CalibConfig& config) { return {config.board_cols, config.board_rows}; }

std::vector<cv::Point3f> board_points(const CalibConfig& config) {
  std::vector<cv::Point3f> points;
  for (int row = 0; row < config.board_rows; ++row) {
    for (int col = 0; col < config.board_cols; ++col) {
      points.emplace_back(static_cast<float>(col * config.square_m),
                          static_cast<float>(row * config.square_m), 0.0f);
    }
  }
  return points;
}

cv::TermCriteria solver_criteria(const CalibConfig& config) {
  return {cv::TermCriteria::COUNT + cv::TermCriteria::EPS, config.solver_max_iterations,
          config.solver_epsilon};
}

/// `coefficients` of D are kept: OpenCV returns 14 whatever the model, the rest fixed at 0.
model::CameraCalibration to_camera(const cv::Mat& K, const cv::Mat& D, cv::Size size,
                                   std::size_t coefficients) {
  model::CameraCalibration camera;
  camera.width = size.width;
  camera.height = size.height;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera.K(r, c) = K.at<double>(r, c);
  }
  const cv::Mat flat = D.reshape(1, 1);
  camera.D.assign(flat.begin<double>(), flat.end<double>());
  if (camera.D.size() > coefficients) camera.D.resize(coefficients);
  return camera;
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

bool is_outlier(double rms_px, double median_px, const CalibConfig& config) {
  return rms_px > config.outlier_min_px && rms_px > config.outlier_factor * median_px;
}

/// Grayscale picture and its board corners, or a reason why not.
struct Detection {
  cv::Mat gray;
  std::vector<cv::Point2f> corners;
  std::string problem;
};

/// The first few reasons pictures were not used, for a message that says more than a count.
template <typename Reports>
std::string first_problems(const Reports& reports) {
  std::string out;
  std::size_t listed = 0, more = 0;
  for (const auto& r : reports) {
    if (r.problem.empty()) continue;
    if (listed == 3) {
      ++more;
      continue;
    }
    out += (listed++ == 0 ? " (" : "; ") + r.problem;
  }
  if (more > 0) out += "; and " + std::to_string(more) + " more";
  return listed > 0 ? out + ")" : out;
}

std::string size_text(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

Detection detect_file(const fs::path& file, const CalibConfig& config) {
  Detection d;
  d.gray = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (d.gray.empty()) {
    d.problem = "cannot read " + file.string() + " (missing or not an image)";
    return d;
  }
  std::optional<std::vector<cv::Point2f>> corners;
  try {
    corners = detect_chessboard(d.gray, config);
  } catch (const cv::Exception& e) {  // a picture too small for OpenCV's thresholds
    d.problem = "no board in " + file.filename().string() + " (" + size_text(d.gray) +
                ": OpenCV cannot search it: " + e.err + ")";
    return d;
  }
  if (!corners) {
    d.problem = "no " + std::to_string(config.board_cols) + "x" +
                std::to_string(config.board_rows) + " board in " + file.filename().string();
  } else {
    d.corners = std::move(*corners);
  }
  return d;
}

/// Mean distance of each camera's corners to the epipolar lines of the other camera's
/// undistorted corners, summed over both cameras, per corner (OpenCV's stereo_calib check).
double epipolar_error_sum(const std::vector<cv::Point2f>& left,
                          const std::vector<cv::Point2f>& right, const cv::Mat& K1,
                          const cv::Mat& D1, const cv::Mat& K2, const cv::Mat& D2,
                          const cv::Mat& F) {
  std::vector<cv::Point2f> undistorted[2];
  cv::undistortPoints(left, undistorted[0], K1, D1, cv::noArray(), K1);
  cv::undistortPoints(right, undistorted[1], K2, D2, cv::noArray(), K2);
  std::vector<cv::Vec3f> lines[2];
  cv::computeCorrespondEpilines(undistorted[0], 1, F, lines[0]);
  cv::computeCorrespondEpilines(undistorted[1], 2, F, lines[1]);
  // F relates undistorted points, so distances are measured on those too.
  const auto& l = undistorted[0];
  const auto& r = undistorted[1];
  double sum = 0.0;
  for (std::size_t j = 0; j < l.size(); ++j) {
    sum += std::fabs(l[j].x * lines[1][j][0] + l[j].y * lines[1][j][1] + lines[1][j][2]) +
           std::fabs(r[j].x * lines[0][j][0] + r[j].y * lines[0][j][1] + lines[0][j][2]);
  }
  return sum;
}

struct StereoSolution {
  cv::Mat K1, D1, K2, D2, R, T, F;
  cv::Mat per_view_errors;  // N x 2, RMS per view and camera
  double rms_px = 0.0;
};

StereoSolution solve_stereo(const std::vector<std::vector<cv::Point2f>>& left,
                            const std::vector<std::vector<cv::Point2f>>& right, cv::Size size,
                            const CalibConfig& config) {
  const std::vector<std::vector<cv::Point3f>> objects(left.size(), board_points(config));
  StereoSolution s;
  cv::Mat E;
  int flags = 0;
  if (config.mode == CalibMode::kJoint) {
    s.K1 = cv::initCameraMatrix2D(objects, left, size, 0);
    s.K2 = cv::initCameraMatrix2D(objects, right, size, 0);
    flags = cv::CALIB_FIX_ASPECT_RATIO | cv::CALIB_ZERO_TANGENT_DIST |
            cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_SAME_FOCAL_LENGTH | cv::CALIB_RATIONAL_MODEL |
            cv::CALIB_FIX_K3 | cv::CALIB_FIX_K4 | cv::CALIB_FIX_K5;
  } else {
    std::vector<cv::Mat> rvecs, tvecs;
    cv::calibrateCamera(objects, left, size, s.K1, s.D1, rvecs, tvecs, 0, solver_criteria(config));
    cv::calibrateCamera(objects, right, size, s.K2, s.D2, rvecs, tvecs, 0, solver_criteria(config));
    flags = cv::CALIB_FIX_INTRINSIC;
  }
  s.rms_px = cv::stereoCalibrate(objects, left, right, s.K1, s.D1, s.K2, s.D2, size, s.R, s.T, E,
                                 s.F, s.per_view_errors, flags, solver_criteria(config));
  return s;
}

}  // namespace

std::optional<std::vector<cv::Point2f>> detect_chessboard(const cv::Mat& gray,
                                                          const CalibConfig& config) {
  std::vector<cv::Point2f> corners;
  bool found = false;
  // Small boards far away are missed at full size; OpenCV's sample retries upscaled.
  for (int scale = 1; scale <= config.max_detection_scale && !found; ++scale) {
    cv::Mat scaled = gray;
    if (scale > 1) cv::resize(gray, scaled, {}, scale, scale, cv::INTER_LINEAR_EXACT);
    found = cv::findChessboardCorners(scaled, board_size(config), corners,
                                      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (found && scale > 1) {
      for (auto& c : corners) c *= 1.0f / static_cast<float>(scale);
    }
  }
  if (!found) return std::nullopt;
  const int half = config.subpix_half_window_px;
  cv::cornerSubPix(gray, corners, {2 * half + 1, 2 * half + 1}, {-1, -1},
                   {cv::TermCriteria::COUNT + cv::TermCriteria::EPS, config.subpix_max_iterations,
                    config.subpix_epsilon_px});
  return corners;
}

MonoCalibrationResult calibrate_camera(const std::vector<fs::path>& images,
                                       const CalibConfig& config) {
  MonoCalibrationResult result;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<std::size_t> used_index;
  cv::Size size;
  for (const auto& file : images) {
    ImageReport report;
    report.file = file;
    Detection d = detect_file(file, config);
    if (d.problem.empty() && size != cv::Size() && d.gray.size() != size) {
      d.problem = file.filename().string() + " is " + size_text(d.gray) + ", unlike the first " +
                  "picture (" + std::to_string(size.width) + "x" + std::to_string(size.height) +
                  ")";
    }
    report.problem = d.problem;
    report.used = d.problem.empty();
    if (report.used) {
      if (size == cv::Size()) size = d.gray.size();
      corners.push_back(std::move(d.corners));
      used_index.push_back(result.images.size());
    }
    result.images.push_back(std::move(report));
  }
  if (corners.size() < kMinViews) {
    throw CalibrationError("the board (" + std::to_string(config.board_cols) + "x" +
                           std::to_string(config.board_rows) + " inner corners) was found in " +
                           std::to_string(corners.size()) + " of " + std::to_string(images.size()) +
                           " pictures; at least " + std::to_string(kMinViews) +
                           " are needed: check --board (inner corners, not squares) and focus" +
                           first_problems(result.images));
  }
  const std::vector<std::vector<cv::Point3f>> objects(corners.size(), board_points(config));
  cv::Mat K, D, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  result.rms_px = cv::calibrateCamera(objects, corners, size, K, D, rvecs, tvecs, std_intrinsics,
                                      std_extrinsics, per_view, 0, solver_criteria(config));
  result.camera = to_camera(K, D, size, kPlumbBobCoefficients);
  std::vector<double> errors;
  for (std::size_t i = 0; i < used_index.size(); ++i) {
    result.images[used_index[i]].rms_px = per_view.at<double>(static_cast<int>(i));
    errors.push_back(per_view.at<double>(static_cast<int>(i)));
  }
  const double median_px = median(errors);
  for (auto& report : result.images) {
    report.outlier = report.used && is_outlier(report.rms_px, median_px, config);
  }
  return result;
}

int StereoCalibrationResult::pairs_used() const {
  return static_cast<int>(
      std::count_if(pairs.begin(), pairs.end(), [](const PairReport& p) { return p.used; }));
}

StereoCalibrationResult calibrate_stereo(const std::vector<ImagePair>& pairs,
                                         const CalibConfig& config) {
  StereoCalibrationResult result;
  std::vector<std::vector<cv::Point2f>> all_left, all_right;
  std::vector<std::size_t> detected_index;
  for (const auto& pair : pairs) {
    PairReport report;
    report.files = pair;
    Detection left = detect_file(pair.left, config);
    Detection right = left.problem.empty() ? detect_file(pair.right, config) : Detection{};
    if (!left.problem.empty()) {
      report.problem = left.problem;
    } else if (!right.problem.empty()) {
      report.problem = right.problem;
    } else if (left.gray.size() != right.gray.size()) {
      report.problem = pair.left.filename().string() + " is " + size_text(left.gray) + " but " +
                       pair.right.filename().string() + " is " + size_text(right.gray);
    } else if (result.image_size != cv::Size() && left.gray.size() != result.image_size) {
      report.problem = pair.left.filename().string() + " is " + size_text(left.gray) +
                       ", unlike the first pair (" + std::to_string(result.image_size.width) + "x" +
                       std::to_string(result.image_size.height) + ")";
    }
    report.detected = report.problem.empty();
    if (report.detected) {
      if (result.image_size == cv::Size()) result.image_size = left.gray.size();
      all_left.push_back(std::move(left.corners));
      all_right.push_back(std::move(right.corners));
      detected_index.push_back(result.pairs.size());
    }
    result.pairs.push_back(std::move(report));
  }
  if (detected_index.size() < kMinViews) {
    throw CalibrationError(
        "the board (" + std::to_string(config.board_cols) + "x" +
        std::to_string(config.board_rows) + " inner corners) was found in both pictures of " +
        std::to_string(detected_index.size()) + " of " + std::to_string(pairs.size()) +
        " pairs; at least " + std::to_string(kMinViews) +
        " are needed: check --board (inner corners, not squares), the "
        "left/right order and focus" +
        first_problems(result.pairs));
  }

  StereoSolution s = solve_stereo(all_left, all_right, result.image_size, config);
  std::vector<std::size_t> used_views(detected_index.size());  // indices into all_left
  for (std::size_t v = 0; v < used_views.size(); ++v) used_views[v] = v;

  auto pair_rms = [&](std::size_t v) {
    const double l = s.per_view_errors.at<double>(static_cast<int>(v), 0);
    const double r = s.per_view_errors.at<double>(static_cast<int>(v), 1);
    return std::sqrt(0.5 * (l * l + r * r));
  };
  std::vector<double> errors;
  for (std::size_t v = 0; v < used_views.size(); ++v) errors.push_back(pair_rms(v));
  const double median_px = median(errors);
  std::vector<std::size_t> kept;
  for (std::size_t v = 0; v < used_views.size(); ++v) {
    PairReport& report = result.pairs[detected_index[v]];
    // First-pass errors; pairs kept in a second pass get that pass's errors below.
    report.rms_left_px = s.per_view_errors.at<double>(static_cast<int>(v), 0);
    report.rms_right_px = s.per_view_errors.at<double>(static_cast<int>(v), 1);
    report.outlier = is_outlier(errors[v], median_px, config);
    if (!report.outlier || !config.drop_outliers) kept.push_back(v);
  }
  if (kept.size() != used_views.size() && kept.size() >= kMinViews) {
    std::vector<std::vector<cv::Point2f>> left, right;
    for (const std::size_t v : kept) {
      left.push_back(all_left[v]);
      right.push_back(all_right[v]);
    }
    s = solve_stereo(left, right, result.image_size, config);
    used_views = kept;
  }

  double epipolar_sum = 0.0;
  std::size_t corner_count = 0;
  for (std::size_t k = 0; k < used_views.size(); ++k) {
    const std::size_t v = used_views[k];
    PairReport& report = result.pairs[detected_index[v]];
    report.used = true;
    report.rms_left_px = s.per_view_errors.at<double>(static_cast<int>(k), 0);
    report.rms_right_px = s.per_view_errors.at<double>(static_cast<int>(k), 1);
    const double sum = epipolar_error_sum(all_left[v], all_right[v], s.K1, s.D1, s.K2, s.D2, s.F);
    report.epipolar_px = sum / static_cast<double>(all_left[v].size());
    epipolar_sum += sum;
    corner_count += all_left[v].size();
  }
  for (auto& report : result.pairs) {
    if (report.detected && !report.used) report.problem = "outlier, dropped (--drop-outliers)";
  }
  result.rms_px = s.rms_px;
  result.epipolar_px = epipolar_sum / static_cast<double>(corner_count);

  const std::size_t coefficients =
      config.mode == CalibMode::kJoint ? kRationalCoefficients : kPlumbBobCoefficients;
  result.rig.left = to_camera(s.K1, s.D1, result.image_size, coefficients);
  result.rig.right = to_camera(s.K2, s.D2, result.image_size, coefficients);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) result.rig.R(r, c) = s.R.at<double>(r, c);
    result.rig.T(r) = s.T.at<double>(r);
  }

  cv::Mat Q;
  cv::stereoRectify(s.K1, s.D1, s.K2, s.D2, result.image_size, s.R, s.T, result.R1, result.R2,
                    result.P1, result.P2, Q, cv::CALIB_ZERO_DISPARITY, 1, result.image_size);
  double row_error_sum = 0.0;
  for (const std::size_t v : used_views) {
    std::vector<cv::Point2f> rectified_left, rectified_right;
    cv::undistortPoints(all_left[v], rectified_left, s.K1, s.D1, result.R1, result.P1);
    cv::undistortPoints(all_right[v], rectified_right, s.K2, s.D2, result.R2, result.P2);
    for (std::size_t j = 0; j < rectified_left.size(); ++j) {
      row_error_sum += std::fabs(rectified_left[j].y - rectified_right[j].y);
    }
  }
  result.rectified_row_error_px = row_error_sum / static_cast<double>(corner_count);
  return result;
}

cv::Mat rectified_side_by_side(const StereoCalibrationResult& result, const ImagePair& pair) {
  const cv::Size size = result.image_size;
  cv::Mat canvas(size.height, 2 * size.width, CV_8UC3, cv::Scalar::all(0));
  const model::CameraCalibration* cameras[2] = {&result.rig.left, &result.rig.right};
  const cv::Mat* rotations[2] = {&result.R1, &result.R2};
  const cv::Mat* projections[2] = {&result.P1, &result.P2};
  const fs::path* files[2] = {&pair.left, &pair.right};
  for (int k = 0; k < 2; ++k) {
    const cv::Mat image = cv::imread(files[k]->string(), cv::IMREAD_COLOR);
    if (image.empty()) {
      throw CalibrationError("cannot read " + files[k]->string() + " for the rectified picture");
    }
    if (image.size() != size) {
      throw CalibrationError(files[k]->string() + " is not the calibrated size " +
                             std::to_string(size.width) + "x" + std::to_string(size.height));
    }
    cv::Mat K(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) K.at<double>(r, c) = cameras[k]->K(r, c);
    }
    const cv::Mat D(cameras[k]->D, true);
    cv::Mat map_x, map_y;
    cv::initUndistortRectifyMap(K, D, *rotations[k], *projections[k], size, CV_32FC1, map_x, map_y);
    cv::Mat half = canvas(cv::Rect(k * size.width, 0, size.width, size.height));
    cv::remap(image, half, map_x, map_y, cv::INTER_LINEAR);
  }
  for (int y = 0; y < canvas.rows; y += 16) {
    cv::line(canvas, {0, y}, {canvas.cols - 1, y}, cv::Scalar(0, 255, 0), 1);
  }
  return canvas;
}

}  // namespace hmc::drivers
