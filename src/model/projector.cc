#include "model/projector.h"

#include <algorithm>
#include <cmath>

namespace hmc::model {
namespace {

constexpr double kNearPlaneM = 0.05;
// A contour point closer than this to an occluder's surface along its ray is not hidden by it,
// so segments that merely touch at a joint do not erase each other's outlines.
constexpr double kOcclusionToleranceM = 0.01;

/// A segment's cone expressed in C for one call, with what the occlusion test needs.
struct PlacedCone {
  Eigen::Matrix3d R_C_S;
  Eigen::Matrix3d R_S_C;
  double inv_depth_ratio = 1.0;
  /// Each camera's eye in the segment frame with z scaled by 1/depth_ratio, computed once per
  /// call because every occlusion ray starts there.
  std::array<Eigen::Vector3d, 2> eye_S;
  std::array<double, 2> eye_radius{};  ///< r(y) at the eye's axial coordinate
  std::array<double, 2> eye_h{};       ///< x^2 + z^2 - r(y)^2 at the eye
  Eigen::Vector3d t_C_S;
  const Cone* cone = nullptr;
  double ymin = 0.0, ymax = 0.0;   ///< axial slab, m
  double alpha = 0.0, beta = 0.0;  ///< r(y) = alpha + beta * y in the circularised frame
  double r_max = 0.0;
  double z_min = 0.0;  ///< nearest axis-end depth in C minus r_max, m
  double z_max = 0.0;  ///< farthest axis-end depth in C plus r_max, m
  bool active = false;
};

/// A 2D capsule around a segment's projected axis that contains its whole silhouette: the cone
/// lies inside the union of balls of radius r_max on its axis, and each ball projects inside
/// a disc of radius f r / (z - r), widened by a margin for off-axis elongation.
struct Capsule2 {
  Eigen::Vector2f a = Eigen::Vector2f::Zero();
  Eigen::Vector2f ab = Eigen::Vector2f::Zero();
  float inv_ab2 = 0.0f;
  float radius2 = 0.0f;
  Eigen::Vector2f lo = Eigen::Vector2f::Zero();  ///< bounding box of the capsule, px
  Eigen::Vector2f hi = Eigen::Vector2f::Zero();
  bool all = false;  ///< unbounded (the segment reaches the near plane)
  bool overlaps(const Capsule2& o) const {
    return all || o.all ||
           (lo.x() <= o.hi.x() && o.lo.x() <= hi.x() && lo.y() <= o.hi.y() && o.lo.y() <= hi.y());
  }
  bool contains(const Eigen::Vector2f& p) const {
    if (all) return true;
    const Eigen::Vector2f ap = p - a;
    const float t = std::clamp(ap.dot(ab) * inv_ab2, 0.0f, 1.0f);
    return (ap - t * ab).squaredNorm() <= radius2;
  }
};

/// Does the open segment from camera k's eye to b (C coordinates) pass through the solid cone
/// before the parameter t_end (< 1, so a point is not hidden by a surface it lies on)?
bool blocks(const PlacedCone& pc, int k, const Eigen::Vector3d& b_C, double t_end) {
  const Eigen::Vector3d& a = pc.eye_S[k];
  Eigen::Vector3d b = pc.R_S_C * (b_C - pc.t_C_S);
  b.z() *= pc.inv_depth_ratio;
  const Eigen::Vector3d d = b - a;
  double t0 = 1e-9;
  double t1 = t_end;
  // Clip to the axial slab.
  if (std::abs(d.y()) < 1e-12) {
    if (a.y() < pc.ymin || a.y() > pc.ymax) return false;
  } else {
    const double inv_dy = 1.0 / d.y();
    double ta = (pc.ymin - a.y()) * inv_dy;
    double tb = (pc.ymax - a.y()) * inv_dy;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t1 < t0) return false;
  }
  // h(t) = x^2 + z^2 - r(y)^2 <= 0 somewhere on [t0, t1]? r >= 0 holds in the slab, so this is
  // exactly "inside the solid". Minimum of a quadratic on an interval: ends and vertex.
  const double ra = pc.eye_radius[k];
  const double rd = pc.beta * d.y();
  const double A = d.x() * d.x() + d.z() * d.z() - rd * rd;
  const double B = 2.0 * (a.x() * d.x() + a.z() * d.z() - ra * rd);
  const double Cq = pc.eye_h[k];
  const auto h = [&](double t) { return (A * t + B) * t + Cq; };
  if (h(t0) <= 0.0 || h(t1) <= 0.0) return true;
  // Vertex at tv = -B / 2A inside (t0, t1) with h(tv) = Cq - B^2 / 4A <= 0, without dividing.
  const double two_a = 2.0 * A;
  return A > 0.0 && -B > two_a * t0 && -B < two_a * t1 && 2.0 * two_a * Cq <= B * B;
}

}  // namespace

Projector::Projector(const BodyModel& model, const StereoRig& rig, const ProjectorConfig& config)
    : model_(model), rig_(rig), config_(config) {
  int total = 0;
  for (int s = 0; s < kSegmentCount; ++s) {
    const Cone& c = model_.cones()[s];
    samples_[s] = std::max(
        2, static_cast<int>(std::lround(std::abs(c.y1 - c.y0) / config_.contour_spacing_m)));
    total += 2 * samples_[s];
  }
  if (total > CameraView::kMaxContourPoints) {
    const double scale = static_cast<double>(CameraView::kMaxContourPoints) / total;
    for (int s = 0; s < kSegmentCount; ++s) {
      samples_[s] = std::max(2, static_cast<int>(std::floor(samples_[s] * scale)));
    }
  }
}

void Projector::project(const Pose& pose, const Eigen::Isometry3d& T_W_C, PartMask mask,
                        ModelView& out) const {
  const Eigen::Isometry3d T_C_W = T_W_C.inverse();
  std::array<PlacedCone, kSegmentCount> placed;
  for (int s = 0; s < kSegmentCount; ++s) {
    PlacedCone& pc = placed[s];
    pc.active = segment_in_mask(s, mask);
    if (!pc.active) continue;
    const Eigen::Isometry3d T_C_S = T_C_W * pose.T_W_S[s];
    pc.R_C_S = T_C_S.linear();
    pc.R_S_C = pc.R_C_S.transpose();
    pc.t_C_S = T_C_S.translation();
    pc.cone = &model_.cones()[s];
    const Cone& c = *pc.cone;
    pc.inv_depth_ratio = 1.0 / c.depth_ratio;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d eye_C(k == 0 ? 0.0 : rig_.baseline_m(), 0.0, 0.0);
      pc.eye_S[k] = pc.R_S_C * (eye_C - pc.t_C_S);
      pc.eye_S[k].z() *= pc.inv_depth_ratio;
    }
    pc.ymin = std::min(c.y0, c.y1);
    pc.ymax = std::max(c.y0, c.y1);
    pc.beta = (c.r1 - c.r0) / (c.y1 - c.y0);
    pc.alpha = c.r0 - pc.beta * c.y0;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d& e = pc.eye_S[k];
      pc.eye_radius[k] = pc.alpha + pc.beta * e.y();
      pc.eye_h[k] = e.x() * e.x() + e.z() * e.z() - pc.eye_radius[k] * pc.eye_radius[k];
    }
    pc.r_max = std::max(c.r0, c.r1) * std::max(1.0, c.depth_ratio);
    const double za = (T_C_S * Eigen::Vector3d(0.0, c.y0, 0.0)).z();
    const double zb = (T_C_S * Eigen::Vector3d(0.0, c.y1, 0.0)).z();
    pc.z_min = std::min(za, zb) - pc.r_max;
    pc.z_max = std::max(za, zb) + pc.r_max;
  }

  out.mask = mask;
  out.has_right = config_.project_right;
  out.head_W = pose.joints[kHeadJoint];
  out.hand_l_W = pose.hand_centre_l;
  out.hand_r_W = pose.hand_centre_r;
  const Eigen::Vector3d head_C = T_C_W * out.head_W;
  const Eigen::Vector3d hand_l_C = T_C_W * out.hand_l_W;
  const Eigen::Vector3d hand_r_C = T_C_W * out.hand_r_W;

  const double fx = rig_.fx(), fy = rig_.fy(), cx = rig_.cx(), cy = rig_.cy();
  const int cameras = config_.project_right ? 2 : 1;
  for (int k = 0; k < cameras; ++k) {
    CameraView& view = out.cameras[k];
    const Eigen::Vector3d eye_C(k == 0 ? 0.0 : rig_.baseline_m(), 0.0, 0.0);
    const auto project = [&](const Eigen::Vector3d& p) -> Eigen::Vector2f {
      const double z = std::max(p.z(), kNearPlaneM);
      return {static_cast<float>(fx * (p.x() - eye_C.x()) / z + cx),
              static_cast<float>(fy * p.y() / z + cy)};
    };
    view.head = project(head_C);
    view.hand_l = project(hand_l_C);
    view.hand_r = project(hand_r_C);

    std::array<Capsule2, kSegmentCount> capsules;
    for (int s = 0; s < kSegmentCount; ++s) {
      const PlacedCone& pc = placed[s];
      SegmentView& sv = view.segments[s];
      if (!pc.active) {
        sv.in_front = false;
        continue;
      }
      const Cone& c = *pc.cone;
      const Eigen::Vector3d a = pc.R_C_S * Eigen::Vector3d(0.0, c.y0, 0.0) + pc.t_C_S;
      const Eigen::Vector3d b = pc.R_C_S * Eigen::Vector3d(0.0, c.y1, 0.0) + pc.t_C_S;
      sv.a = project(a);
      sv.b = project(b);
      sv.in_front = a.z() > kNearPlaneM && b.z() > kNearPlaneM;
      const double mid_z = 0.5 * (a.z() + b.z());
      sv.depth_m = static_cast<float>(mid_z);
      sv.half_width_px =
          static_cast<float>(fx * 0.5 * (c.r0 + c.r1) / std::max(mid_z, kNearPlaneM));
      Capsule2& capsule = capsules[s];
      const double near_z = std::min(a.z(), b.z()) - pc.r_max;
      if (near_z <= kNearPlaneM) {
        capsule.all = true;
      } else {
        const float radius = 1.25f * static_cast<float>(fx * pc.r_max / near_z) + 1.0f;
        capsule.a = sv.a;
        capsule.ab = sv.b - sv.a;
        const float ab2 = capsule.ab.squaredNorm();
        capsule.inv_ab2 = ab2 > 1e-6f ? 1.0f / ab2 : 0.0f;
        capsule.radius2 = radius * radius;
        capsule.lo = sv.a.cwiseMin(sv.b).array() - radius;
        capsule.hi = sv.a.cwiseMax(sv.b).array() + radius;
        capsule.all = false;
      }
    }

    int count = 0;
    int total = 0;
    for (int s = 0; s < kSegmentCount; ++s) {
      const PlacedCone& pc = placed[s];
      if (!pc.active) continue;
      const Cone& c = *pc.cone;
      // Camera centre in the segment frame, circularised (z scaled by 1/depth_ratio): the
      // contour condition e.x cos(phi) + e.z sin(phi) = r0 - beta*y0 + beta*e.y is then
      // independent of y, so both contours are rulings.
      const Eigen::Vector3d& e = pc.eye_S[k];
      const double rho = std::hypot(e.x(), e.z());
      const double rhs = pc.alpha + pc.beta * e.y();
      if (rho <= 1e-9 || std::abs(rhs) >= rho) continue;  // seen end-on or from inside
      const double psi = std::atan2(e.z(), e.x());
      const double half = std::acos(rhs / rho);
      // Occluders worth testing point by point: nearer somewhere, and overlapping in the image.
      std::array<int, kSegmentCount> occluders;
      int occluder_count = 0;
      if (config_.hidden_part_removal) {
        for (int j = 0; j < kSegmentCount; ++j) {
          if (j == s || !placed[j].active || placed[j].z_min > pc.z_max) continue;
          if (capsules[j].overlaps(capsules[s])) occluders[occluder_count++] = j;
        }
      }
      const int n = samples_[s];
      for (const double phi : {psi + half, psi - half}) {
        const double cphi = std::cos(phi), sphi = std::sin(phi);
        for (int i = 0; i < n; ++i) {
          const double y = c.y0 + (i + 0.5) / n * (c.y1 - c.y0);
          const double r = pc.alpha + pc.beta * y;
          const Eigen::Vector3d p_S(r * cphi, y, c.depth_ratio * r * sphi);
          const Eigen::Vector3d p_C = pc.R_C_S * p_S + pc.t_C_S;
          ++total;
          if (p_C.z() <= kNearPlaneM) continue;
          const Eigen::Vector2f px = project(p_C);
          bool hidden = false;
          double t_end = -1.0;  // computed on the first candidate occluder
          for (int o = 0; o < occluder_count && !hidden; ++o) {
            const int j = occluders[o];
            if (placed[j].z_min > p_C.z() || !capsules[j].contains(px)) continue;
            if (t_end < 0.0) {
              t_end = std::max(0.0, 1.0 - kOcclusionToleranceM / (p_C - eye_C).norm());
            }
            hidden = t_end > 0.0 && blocks(placed[j], k, p_C, t_end);
          }
          if (hidden) continue;
          if (count < CameraView::kMaxContourPoints) {
            view.contour[count] = px;
            view.contour_segment[count] = static_cast<uint8_t>(s);
            ++count;
          }
        }
      }
    }
    view.contour_count = count;
    view.contour_total = total;
  }
}

}  // namespace hmc::model
