// Projection of a posed body into the rectified stereo pair: occluding-contour sample points
// of every cone (closed form for a cone seen from a camera centre) with hidden-part removal,
// head and hand points in 2D and 3D, and per-segment image footprints for colour ROIs.
// Units: pixels of the processed image; metres in W.
// Thread-safety: Projector is immutable after construction; project() is const and writes
// only into the caller's ModelView, so one Projector serves all threads, one ModelView each.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "core/config.h"
#include "model/body_model.h"
#include "model/stereo_rig.h"

namespace hmc::model {

struct ProjectorConfig {
  /// Spacing of contour sample points along each cone, m.
  double contour_spacing_m = 0.04;
  /// Drop contour points hidden by a nearer segment.
  bool hidden_part_removal = true;
  /// Also project into the right camera. No cue reads the right view's contour (cue 3d scores
  /// in W), so it is off: that saves a large share of the per-particle cost, and the right view
  /// of ModelView is left empty.
  bool project_right = false;
  /// Work out whether the face and the palms can show skin to each camera (CameraView), so a
  /// cue can stop asking for skin where the model itself says none can be seen.
  bool skin_visibility = true;
  /// The face shows skin while the angle between its forward direction and the line of sight
  /// to the camera stays under this, deg (a profile still shows a cheek; a head bent over to
  /// pick something up shows hair).
  double face_visible_max_angle_deg = 80.0;
  /// With skin_visibility, also count a palm behind the torso or head as showing no skin.
  bool hand_occlusion = true;

  template <typename Archive>
  void serialize(Archive& a) {
    a("contour_spacing_m", contour_spacing_m, config::Range{0.005, 0.5});
    a("hidden_part_removal", hidden_part_removal);
    a("project_right", project_right);
    a("skin_visibility", skin_visibility);
    a("face_visible_max_angle_deg", face_visible_max_angle_deg, config::Range{0.0, 180.0});
    a("hand_occlusion", hand_occlusion);
  }
};

/// The image footprint of one segment in one camera.
struct SegmentView {
  Eigen::Vector2f a = Eigen::Vector2f::Zero();  ///< projected proximal axis point, px
  Eigen::Vector2f b = Eigen::Vector2f::Zero();  ///< projected distal axis point, px
  float half_width_px = 0.0f;                   ///< mean projected radius, px
  float depth_m = 0.0f;                         ///< depth of the midpoint in C, m
  bool in_front = false;                        ///< both ends in front of the camera
};

/// One camera's view of the model.
struct CameraView {
  static constexpr int kMaxContourPoints = 512;
  /// Visible contour sample points, px; only the first `contour_count` are valid.
  std::array<Eigen::Vector2f, kMaxContourPoints> contour;
  /// Segment each contour point belongs to.
  std::array<uint8_t, kMaxContourPoints> contour_segment;
  int contour_count = 0;
  /// Contour points before hidden-part removal (visible + hidden), for normalisation.
  int contour_total = 0;
  Eigen::Vector2f head = Eigen::Vector2f::Zero();    ///< face skin centroid (head_W), px
  Eigen::Vector2f hand_l = Eigen::Vector2f::Zero();  ///< left hand centre, px
  Eigen::Vector2f hand_r = Eigen::Vector2f::Zero();  ///< right hand centre, px
  /// Whether the face turns towards this camera (ProjectorConfig::face_visible_max_angle_deg)
  /// and its skin centroid (head) projects inside the image.
  bool face_visible = true;
  /// Whether each palm centre projects inside the image, clear of the torso and head.
  bool hand_l_visible = true;
  bool hand_r_visible = true;
  /// Whether each visible palm centre sits behind something nearer in the scene (a table, a
  /// box): set by the likelihood from the measured depth, never by the projector.
  bool hand_l_occluded = false;
  bool hand_r_occluded = false;
  std::array<SegmentView, kSegmentCount> segments;
};

/// What a cue needs of one particle.
struct ModelView {
  std::array<CameraView, 2> cameras;  ///< [0] left, [1] right (right valid if projected)
  bool has_right = false;
  PartMask mask = PartMask::kFullBody;
  Eigen::Vector3d head_W = Eigen::Vector3d::Zero();        ///< face skin centroid in W, m
  Eigen::Vector3d hand_l_W = Eigen::Vector3d::Zero();      ///< left hand centre in W, m
  Eigen::Vector3d hand_r_W = Eigen::Vector3d::Zero();      ///< right hand centre in W, m
  Eigen::Vector3d shoulder_l_W = Eigen::Vector3d::Zero();  ///< left shoulder in W, m
  Eigen::Vector3d shoulder_r_W = Eigen::Vector3d::Zero();  ///< right shoulder in W, m
  Eigen::Vector3d elbow_l_W = Eigen::Vector3d::Zero();     ///< left elbow in W, m
  Eigen::Vector3d elbow_r_W = Eigen::Vector3d::Zero();     ///< right elbow in W, m
};

class Projector {
 public:
  Projector(const BodyModel& model, const StereoRig& rig, const ProjectorConfig& config = {});

  /// Projects `pose` with the head at `T_W_C` (from StereoRig::T_W_C at the frame's pan/tilt).
  /// Writes into `out`; allocates nothing.
  void project(const Pose& pose, const Eigen::Isometry3d& T_W_C, PartMask mask,
               ModelView& out) const;

  const StereoRig& rig() const { return rig_; }
  const BodyModel& model() const { return model_; }
  /// Contour samples per side of each segment's cone.
  int samples_per_side(int segment) const { return samples_[segment]; }

 private:
  const BodyModel& model_;
  const StereoRig& rig_;
  ProjectorConfig config_;
  std::array<int, kSegmentCount> samples_{};
  double face_visible_cos_ = 0.0;  ///< cos(face_visible_max_angle_deg)
};

}  // namespace hmc::model
