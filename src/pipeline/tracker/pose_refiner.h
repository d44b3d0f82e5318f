// Local refinement of the filter's estimate against the person's shape in depth (issue 26,
// item 3): the filter finds the basin, a few Levenberg-Marquardt steps find its bottom (Gall et
// al., "Optimization and filtering for human motion capture", IJCV 2010). No colour is used.
// The residuals, in metres:
//  - data -> model: each 3D point of the upper body of the person region the estimate stands
//    on (the depth map back-projected, on a grid) against the nearest capsule of the model (its
//    cone's axis and elliptical cross-section): the signed distance to that capsule's surface,
//    truncated at inlier_m (another body part the model lacks, or clutter, does not pull);
//  - model -> region, when that region is the best one (the one with a distance transform):
//    samples along each arm segment's axis against the region's distance transform, where the
//    projected capsule sticks out of the region, in metres at the sample's depth;
//  - a prior holding each component near the filter's estimate.
// The refined estimate is what the tracker reports (state and joints). The filter, its
// proposals and the appearance it learns keep the filter's own estimate, so a refinement into
// a wrong basin cannot carry the track away with it.
// Jacobians are analytic: BodyModel::point_jacobian through the pinhole projection and the
// distance transform's image gradient. Frames: C is the rectified left camera of the frame, W
// the robot frame; pixels are those of the cue processing size. Thread-safety:
// thread-compatible (scratch buffers; one thread calls refine at a time).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "core/config.h"
#include "cues/person/person_detector.h"
#include "cues/person/silhouette.h"
#include "model/body_model.h"

namespace hmc::pipeline {

struct PoseRefinerConfig {
  /// Refine the estimate against the person region it stands on, whatever the track's status
  /// (needs the person stage, which runs with monitor.enabled), true/false.
  bool enabled = true;
  /// Levenberg-Marquardt iterations per frame, count.
  int iterations = 4;
  /// Region points taken for the data -> model residuals, count.
  int max_points = 160;
  /// Region points farther than this from every capsule surface cost a constant and do not
  /// pull, m.
  double inlier_m = 0.15;
  /// Standard deviation of a residual, m.
  double sigma_m = 0.03;
  /// How far the refinement may move the estimate: the prior's standard deviations of the
  /// torso position (m) and of every angle (rad).
  double prior_position_m = 0.05;
  double prior_angle_rad = 0.15;

  template <typename Archive>
  void serialize(Archive& a) {
    a("enabled", enabled);
    a("iterations", iterations, config::Range{1, 50});
    a("max_points", max_points, config::Range{8, 4096});
    a("inlier_m", inlier_m, config::Range{0.01, 1.0});
    a("sigma_m", sigma_m, config::Range{0.001, 1.0});
    a("prior_position_m", prior_position_m, config::Range{0.001, 10.0});
    a("prior_angle_rad", prior_angle_rad, config::Range{0.001, 10.0});
  }
};

struct RefineInput {
  const cues::PersonMeasurement* person = nullptr;
  /// The candidate of `person` the estimate stands on (TrackMonitor::judge), index.
  int candidate = 0;                                        ///< depth, labels, distance transform
  model::State state = model::State::Zero();                ///< the filter's estimate
  Eigen::Isometry3d T_C_W = Eigen::Isometry3d::Identity();  ///< the frame's camera pose
};

struct RefineOutput {
  model::State state = model::State::Zero();  ///< refined (the input when nothing was done)
  bool refined = false;                       ///< a best region was there and a step was taken
  int points = 0;         ///< region points within inlier_m of the refined model's surface, count
  int region_points = 0;  ///< region points with a measured depth, count
  double cost_before = 0.0;  ///< half the sum of squared weighted residuals
  double cost_after = 0.0;
};

class PoseRefiner {
 public:
  PoseRefiner(const model::BodyModel& body, const PoseRefinerConfig& config);

  /// Refines `in.state` against `in.person`'s best region into `out`. Deterministic; the
  /// refined state stays within the body's joint limits. Allocates only while its buffers grow.
  void refine(const RefineInput& in, RefineOutput& out);

  /// Half the sum of squared weighted residuals of `x`, the prior against `x0` included, over
  /// the region points of the last refine() call: the value refine() minimises. With
  /// `gradient`, also its gradient with respect to x (analytic, what refine() steps along).
  double cost(const model::State& x, const model::State& x0, const Eigen::Isometry3d& T_C_W,
              const cues::PersonMeasurement& person, model::State* gradient = nullptr);

  const PoseRefinerConfig& config() const { return config_; }

 private:
  using Hessian = Eigen::Matrix<double, model::kStateDim, model::kStateDim>;
  using Row = Eigen::Matrix<double, 1, model::kStateDim>;
  /// The signed distance of q_W to `segment`'s surface in the current pose_, m (infinite on the
  /// axis); with `J_attached` (d q/d x of q as a point of that segment), also its derivative.
  double surface_distance(int segment, const Eigen::Vector3d& q_W,
                          const model::PointJacobian* J_attached, Row* row) const;
  /// The cost of x, and with H and g its Gauss-Newton normal equations (added to them).
  double accumulate(const model::State& x, const model::State& x0, const Eigen::Isometry3d& T_C_W,
                    const cues::PersonMeasurement& person, Hessian* H, model::State* g,
                    int* points);

  const model::BodyModel& body_;
  PoseRefinerConfig config_;
  cues::SilhouetteConfig sampling_;
  cues::Silhouette region_;
  std::vector<Eigen::Vector3d> points_W_;
  bool with_distance_ = false;  ///< the points' region has the distance transform (the best)
  model::Pose pose_;
  std::array<Eigen::Isometry3d, model::kSegmentCount> T_S_W_;  ///< pose_'s, inverted
  model::PointJacobian jacobian_;
};

}  // namespace hmc::pipeline
