// The synthetic stereo camera: renders the person (sim/render/body.h) in a scene
// (sim/render/scene.h) into both cameras of a rig with a per-pixel z-buffer, then applies the
// camera effects (sim/render/camera_effects.h). Motion blur integrates the person over the
// exposure: the pose is sampled at several instants (more when the image motion is larger)
// and averaged. The background is cached per pan/tilt. Other people in the room (ExtraBody)
// are drawn the same way into the same z-buffer, at the same exposure instants.
//
// Geometry: each physical camera (unrectified, as a real one delivers) is placed with
// model::StereoRig::T_W_C(pan, tilt) and the calibration's R, T; images follow the PTU. The
// right camera may be rendered slightly off that calibration (RenderConfig's right_camera_*
// errors), as a rig whose calibration has gone stale: the tracker still uses the nominal one.
// Thread-safety: a StereoRenderer is thread-compatible (one thread calls render at a time); it
// renders the two cameras in parallel with tbb::parallel_for, deterministically: the output
// depends only on the seed and the inputs, never on thread count or timing.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "core/config.h"
#include "model/calibration.h"
#include "model/stereo_rig.h"
#include "sim/render/body.h"
#include "sim/render/camera_effects.h"
#include "sim/render/scene.h"
#include "sim/render/subject.h"

namespace hmc::sim {

struct RenderConfig {
  /// Exposure time, centred on the frame time; sets the motion blur, s.
  double exposure_s = 0.012;
  /// Largest image motion of a body point between two exposure samples, px.
  double blur_step_px = 2.0;
  /// Most exposure samples per frame (odd), samples.
  int max_exposure_samples = 7;
  /// Gaussian blur of the optics, applied after distortion; sigma in px (0 for none).
  double optics_blur_px = 0.6;
  /// Draw thighs, shins and feet.
  bool legs = true;
  /// Stereo mis-calibration: rotation vector of the rendered right camera relative to the
  /// calibrated one (right camera frame), rad.
  std::array<double, 3> right_camera_rotation_error_rad{0.0, 0.0, 0.0};
  /// Stereo mis-calibration: offset of the rendered right camera from the calibrated one,
  /// applied after the rotation, in the calibrated right camera frame, m.
  std::array<double, 3> right_camera_translation_error_m{0.0, 0.0, 0.0};
  CameraEffectsConfig effects;

  template <typename Archive>
  void serialize(Archive& a) {
    a("exposure_s", exposure_s, config::Range{0.0, 0.1});
    a("blur_step_px", blur_step_px, config::Range{0.25, 50.0});
    a("max_exposure_samples", max_exposure_samples, config::Range{1, 31});
    a("optics_blur_px", optics_blur_px, config::Range{0.0, 5.0});
    a("legs", legs);
    a("right_camera_rotation_error_rad", right_camera_rotation_error_rad,
      config::Range{-0.05, 0.05});
    a("right_camera_translation_error_m", right_camera_translation_error_m,
      config::Range{-0.02, 0.02});
    a("effects", effects);
  }
  void validate() const;
};

using PointSet = std::array<Eigen::Vector3d, kPointCount>;

/// Gives the skeleton map's points in W (m) at time t (s).
using PoseAt = std::function<void(double t_s, PointSet& out)>;

/// Another person in the room: drawn like the main one, in the same z-buffer, but only the
/// main person is the ground truth.
struct ExtraBody {
  SubjectConfig subject;
  /// Their skeleton map's points; called like render()'s `pose_at`.
  PoseAt pose_at;
};

/// One rendered stereo pair.
struct StereoImages {
  cv::Mat left, right;                ///< CV_8UC3 BGR, the cameras' sizes
  cv::Mat left_labels, right_labels;  ///< CV_8U SurfaceLabel per pixel, same sizes
};

class StereoRenderer {
 public:
  /// Throws std::invalid_argument for a calibration the rig geometry rejects (model::StereoRig)
  /// and config::ConfigError for an invalid config. `extra_bodies` are other people drawn in
  /// every frame; their pose_at must stay callable while this renderer lives.
  StereoRenderer(const model::StereoCalibration& calib, const RenderConfig& config,
                 const SubjectConfig& subject, std::shared_ptr<const Scene> scene, uint64_t seed,
                 std::vector<ExtraBody> extra_bodies = {});
  ~StereoRenderer();
  StereoRenderer(const StereoRenderer&) = delete;
  StereoRenderer& operator=(const StereoRenderer&) = delete;

  /// Renders frame `frame` at time t_s (the exposure's centre) with the PTU at pan/tilt (rad).
  /// `pose_at` (and each extra body's) is called for each exposure sample (from this thread,
  /// before rendering).
  void render(uint64_t frame, double t_s, double pan_rad, double tilt_rad, const PoseAt& pose_at,
              StereoImages& out);

  /// Physical camera poses in W for the PTU angles: T_W_cam for camera 0 (left) or 1 (right),
  /// the right one as rendered (with RenderConfig's mis-calibration, if any).
  Eigen::Isometry3d T_W_camera(int camera, double pan_rad, double tilt_rad) const;

  /// Exposure samples the last render used (1 = no motion blur).
  int last_exposure_samples() const { return last_samples_; }

 private:
  struct Camera;
  void render_camera(int camera, double t_s, uint64_t frame, double pan_rad, double tilt_rad,
                     cv::Mat& image, cv::Mat& labels);

  model::StereoCalibration calib_;
  RenderConfig config_;
  SubjectConfig subject_;
  std::vector<ExtraBody> extra_bodies_;
  std::shared_ptr<const Scene> scene_;
  Eigen::Isometry3d T_C_cam_ = Eigen::Isometry3d::Identity();  ///< physical left in rectified C
  std::unique_ptr<model::StereoRig> rig_;
  /// The rendered right camera in the calibrated one; applied only when not identity, so a
  /// zero error leaves the images byte-identical.
  Eigen::Isometry3d T_right_error_ = Eigen::Isometry3d::Identity();
  bool right_error_ = false;
  std::array<std::unique_ptr<Camera>, 2> cameras_;
  std::vector<BodyGeometry> samples_W_;  ///< the body at each exposure sample, W
  /// Per extra body, the body at each exposure sample, W.
  std::vector<std::vector<BodyGeometry>> extra_samples_W_;
  int sample_count_ = 1;
  int last_samples_ = 1;
};

}  // namespace hmc::sim
