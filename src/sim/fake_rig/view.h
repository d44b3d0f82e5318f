// The view of a stereo head that turned: how hmc-fake-rig --ptu renders a recording at the
// pan-tilt unit's current angles instead of the recorded ones.
//
// A camera turning about its own centre sees the same rays, rotated: x_now = R x_then in
// normalised (undistorted) coordinates, whatever the scene. A camera off the rotation axes
// (the right camera; both, with a mount that offsets them) also moves by t, and then only the
// points of one plane map exactly: x_now ~ (R + t n^T / d) x_then for the plane n^T x = d in
// the recorded camera's coordinates. The plane taken faces the recorded camera at the person's
// depth, so the person lands where a camera there would see them; the background behind has a
// small parallax error (about a pixel per 0.1 rad at 3 m). Lens distortion is undone before
// the map and applied after it, so a served image is distorted like a real one from that lens.
// Frames and units as in model/calibration.h: W, metres, radians.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "model/calibration.h"

namespace hmc::sim {

/// The map of normalised coordinates x_now ~ M x_then from the recorded view of `camera`
/// (0 left, 1 right) of `recorded`, taken with the head at (`pan0_rad`, `tilt0_rad`), to the
/// same camera at (`pan_rad`, `tilt_rad`). `person_W`: a point of the person in W, whose depth
/// sets the plane; not finite (or behind the camera), M is the pure rotation. The PTU mount is
/// `recorded.ptu`, or the left camera on the axes without one.
Eigen::Matrix3d view_map(const model::StereoCalibration& recorded, int camera, double pan0_rad,
                         double tilt0_rad, double pan_rad, double tilt_rad,
                         const Eigen::Vector3d& person_W);

/// Renders one camera's served view from its recorded image through a view_map, with both
/// cameras' lens distortion. Thread-compatible (one per camera's streaming thread); the maps
/// are preallocated, so rendering does not allocate after the first call.
class TurnedView {
 public:
  /// `then`: the recording's camera; `now`: the served camera (same lens, maybe a crop).
  TurnedView(const model::CameraCalibration& then, const model::CameraCalibration& now);
  /// `out` gets the served size; black where the recorded view saw nothing.
  void render(const cv::Mat& recorded, const Eigen::Matrix3d& M_now_then, cv::Mat& out);

 private:
  Eigen::Matrix3d K_then_;
  std::vector<double> D_then_;
  cv::Size size_;
  std::vector<cv::Point2f> rays_now_;  ///< undistorted normalised ray of each served pixel
  std::vector<cv::Point3f> rays_then_;
  std::vector<cv::Point2f> pixels_then_;
  double max_ray_sq_ = 0.0;  ///< beyond this squared radius a ray is outside the recorded view
  cv::Mat no_motion_ = cv::Mat::zeros(3, 1, CV_64F);
  cv::Mat map_x_, map_y_;
};

}  // namespace hmc::sim
