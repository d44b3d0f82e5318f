// A drawn test world for the cue tests: the default stereo head at 320x240, the average body,
// and a renderer that paints the body's cones as filled polygons (far to near) over a textured
// background, with skin-coloured head and hands and distinct shirt colours, straight into a
// PreprocessedFrame (rectified images).
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <random>

#include "cues/preprocess/preprocessed_frame.h"
#include "model/body_model.h"
#include "model/calibration.h"
#include "model/projector.h"
#include "model/stereo_rig.h"

namespace hmc::cues::testing {

/// BGR colours of the drawn person. Skin is inside the Soriano locus; the rest is not.
inline const cv::Scalar kSkinBgr(95, 135, 205);
inline const cv::Scalar kShirtBgr(150, 70, 40);
inline const cv::Scalar kUpperArmBgr(60, 140, 60);
inline const cv::Scalar kForearmBgr(150, 150, 40);

struct Scene {
  explicit Scene(cv::Size processing_size = cv::Size(320, 240));
  model::StereoCalibration calib;
  std::unique_ptr<model::StereoRig> rig;
  std::unique_ptr<model::BodyModel> body;
  std::unique_ptr<model::Projector> projector;  ///< what the cues score with
  std::unique_ptr<model::Projector> renderer;   ///< no hidden-part removal, both cameras
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();

  /// A pose with arms away from the body so head and hands are separate blobs.
  model::State test_state() const;
  /// Renders `x` into both images of `out` (allocating them) with a seeded background.
  void render(const model::State& x, PreprocessedFrame& out, uint32_t seed = 1) const;
  /// Projects `x` with the scoring projector.
  void project(const model::State& x, model::PartMask mask, model::ModelView& view) const;
};

/// Paints a textured, non-skin background (smooth low-contrast blobs, seeded).
void paint_background(cv::Mat& bgr, uint32_t seed);

/// Random perturbations of at least 10 cm (position, random direction) or 0.3 rad (one angle),
/// clamped to the joint limits; `kind` in 0..14 (0 = position, 1..13 = angle index + 0) is
/// reported so tests can say which failed.
struct Perturbation {
  model::State x;
  int component;  ///< -1 for a position perturbation, else the angle's StateIndex
};
Perturbation perturb(const model::State& x, const model::JointLimits& limits, std::mt19937& rng);

}  // namespace hmc::cues::testing
