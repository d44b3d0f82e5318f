#include "model/projector.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace hmc::model {
namespace {

constexpr double kNearPlaneM = 0.05;
// The constructor caps the samples over both sides of all segments at kMaxContourPoints, so no
// side has more than half of them.
constexpr int kMaxSide = CameraView::kMaxContourPoints / 2;
// Slack on Capsule2 bounding-box tests, far above float rounding, so a box test never rejects
// a point Capsule2::contains accepts.
constexpr float kBoxMarginPx = 0.01f;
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

/// Can any point of the image segment [pf, qf] lie inside the capsule? Compares bounding boxes
/// with a margin far above float rounding, so it never rejects what contains() accepts.
bool segment_may_touch(const Capsule2& c, const Eigen::Vector2f& pf, const Eigen::Vector2f& qf) {
  if (c.all) return true;
  return !(std::max(pf.x(), qf.x()) < c.lo.x() - kBoxMarginPx ||
           std::min(pf.x(), qf.x()) > c.hi.x() + kBoxMarginPx ||
           std::max(pf.y(), qf.y()) < c.lo.y() - kBoxMarginPx ||
           std::min(pf.y(), qf.y()) > c.hi.y() + kBoxMarginPx);
}

/// The samples of one contour ruling: sample i is p0 + i dp in C, so everything about it is a
/// low-degree polynomial in i.
struct Ruling {
  /// |p - eye|^2 = l0 + l1 i + l2 i^2, for the occlusion tolerance.
  double l0 = 0.0, l1 = 0.0, l2 = 0.0;
  std::array<double, kMaxSide> z;  ///< depth in C, m
  std::array<float, kMaxSide> u;   ///< image x, px
  std::array<float, kMaxSide> v;   ///< image y, px
  std::array<bool, kMaxSide> hidden;
};

/// The occlusion test of one ruling's samples against one occluder. The ray from camera k's eye
/// e to sample i, in the occluder's frame with z scaled by 1/depth_ratio, is d(i) = d0 + i dd;
/// along it h(t) = x^2 + z^2 - r(y)^2 = A t^2 + B t + cq, with A and B polynomials in i.
struct RayTest {
  // Deliberately uninitialised: set() fills every field before use, and one is made per
  // ruling and occluder, often enough for zeroing to show in profiles.
  bool eye_in_slab;
  double dy0, dy1;          ///< d.y = dy0 + dy1 i
  double a0, a1, a2;        ///< A = a0 + a1 i + a2 i^2
  double b0, b1;            ///< B = b0 + b1 i
  double cq;                ///< h at the eye
  double slab_lo, slab_hi;  ///< ymin - e.y, ymax - e.y

  void set(const PlacedCone& occ, int k, const Eigen::Vector3d& p0_C, const Eigen::Vector3d& dp_C) {
    const Eigen::Vector3d& e = occ.eye_S[k];
    Eigen::Vector3d d0 = occ.R_S_C * (p0_C - occ.t_C_S);
    d0.z() *= occ.inv_depth_ratio;
    d0 -= e;
    Eigen::Vector3d dd = occ.R_S_C * dp_C;
    dd.z() *= occ.inv_depth_ratio;
    // In (x, z, beta y) with metric diag(1, 1, -1): A = d.d and B = 2 w.d, w = (e.x, e.z, r(e.y)).
    const double u0 = d0.x(), u1 = d0.z(), u2 = occ.beta * d0.y();
    const double v0 = dd.x(), v1 = dd.z(), v2 = occ.beta * dd.y();
    const double w0 = e.x(), w1 = e.z(), w2 = occ.eye_radius[k];
    dy0 = d0.y();
    dy1 = dd.y();
    a0 = u0 * u0 + u1 * u1 - u2 * u2;
    a1 = 2.0 * (u0 * v0 + u1 * v1 - u2 * v2);
    a2 = v0 * v0 + v1 * v1 - v2 * v2;
    b0 = 2.0 * (w0 * u0 + w1 * u1 - w2 * u2);
    b1 = 2.0 * (w0 * v0 + w1 * v1 - w2 * v2);
    cq = occ.eye_h[k];
    slab_lo = occ.ymin - e.y();
    slab_hi = occ.ymax - e.y();
    eye_in_slab = e.y() >= occ.ymin && e.y() <= occ.ymax;
  }

  /// Does the open segment from the eye to sample i pass through the solid cone before
  /// t_end = 1 - tolerance / |p - eye| (< 1, so a point is not hidden by a surface it lies on)?
  bool hides(const Ruling& ruling, double i) const {
    const double A = (a2 * i + a1) * i + a0;
    const double B = b1 * i + b0;
    // Cheap sufficient conditions for "no", needing neither t_end nor the slab: with h convex
    // (A > 0), the whole line misses the cone, or h only grows from the eye on, or h still
    // falls at the contour point (t = 1) and is positive there.
    if (A > 0.0 &&
        (B * B < 4.0 * A * cq || (B >= 0.0 && cq > 0.0) || (-B >= 2.0 * A && A + B + cq > 0.0))) {
      return false;
    }
    const double dist = std::sqrt((ruling.l2 * i + ruling.l1) * i + ruling.l0);
    const double t_end = std::max(0.0, 1.0 - kOcclusionToleranceM / dist);
    if (!(t_end > 0.0)) return false;
    double t0 = 1e-9;
    double t1 = t_end;
    // Clip to the axial slab.
    const double dy = dy0 + dy1 * i;
    if (std::abs(dy) < 1e-12) {
      if (!eye_in_slab) return false;
    } else {
      const double inv_dy = 1.0 / dy;
      const double ta = slab_lo * inv_dy, tb = slab_hi * inv_dy;
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
      if (t1 < t0) return false;
    }
    // h(t) <= 0 somewhere on [t0, t1]? r >= 0 holds in the slab, so this is exactly "inside
    // the solid". Minimum of a quadratic on an interval: ends and vertex.
    const auto h = [&](double t) { return (A * t + B) * t + cq; };
    if (h(t0) <= 0.0 || h(t1) <= 0.0) return true;
    // Vertex at tv = -B / 2A inside (t0, t1) with h(tv) = cq - B^2 / 4A <= 0, without dividing.
    const double two_a = 2.0 * A;
    return A > 0.0 && -B > two_a * t0 && -B < two_a * t1 && 2.0 * two_a * cq <= B * B;
  }
};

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
  // project() keeps one side's samples in fixed scratch arrays; the cap above implies this.
  for (int s = 0; s < kSegmentCount; ++s) {
    if (samples_[s] > kMaxSide) {
      throw std::logic_error("Projector: segment " + std::to_string(s) + " has " +
                             std::to_string(samples_[s]) + " samples per side, more than " +
                             std::to_string(kMaxSide));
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
    // Axis points are y times the y column: without -ffast-math a full product with the zero
    // components would not be folded away.
    const double za = pc.t_C_S.z() + c.y0 * pc.R_C_S(2, 1);
    const double zb = pc.t_C_S.z() + c.y1 * pc.R_C_S(2, 1);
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
      const double inv_z = 1.0 / std::max(p.z(), kNearPlaneM);
      return {static_cast<float>(fx * (p.x() - eye_C.x()) * inv_z + cx),
              static_cast<float>(fy * p.y() * inv_z + cy)};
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
      const Eigen::Vector3d a = c.y0 * pc.R_C_S.col(1) + pc.t_C_S;
      const Eigen::Vector3d b = c.y1 * pc.R_C_S.col(1) + pc.t_C_S;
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
    Ruling ruling;  // scratch, reused by every ruling of this camera
    for (int s = 0; s < kSegmentCount; ++s) {
      const PlacedCone& pc = placed[s];
      if (!pc.active) continue;
      const Cone& c = *pc.cone;
      // Camera centre in the segment frame, circularised (z scaled by 1/depth_ratio): the
      // contour condition e.x cos(phi) + e.z sin(phi) = r0 - beta*y0 + beta*e.y is then
      // independent of y, so both contours are rulings.
      const Eigen::Vector3d& e = pc.eye_S[k];
      const double rho = std::sqrt(e.x() * e.x() + e.z() * e.z());
      const double rhs = pc.alpha + pc.beta * e.y();
      if (rho <= 1e-9 || std::abs(rhs) >= rho) continue;  // seen end-on or from inside
      // The rulings sit at phi = psi +- acos(rhs / rho) with psi = atan2(e.z, e.x); angle
      // addition gives their cos and sin without any trigonometric call.
      const double inv_rho = 1.0 / rho;
      const double cpsi = e.x() * inv_rho, spsi = e.z() * inv_rho;
      const double q = rhs * inv_rho;
      const double sh = std::sqrt(std::max(0.0, 1.0 - q * q));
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
      const double dy = (c.y1 - c.y0) / n;
      const double y_first = c.y0 + 0.5 * dy;
      const double r_first = pc.alpha + pc.beta * y_first;
      const double dr = pc.beta * dy;
      const std::array<std::array<double, 2>, 2> rulings{
          {{cpsi * q - spsi * sh, spsi * q + cpsi * sh},
           {cpsi * q + spsi * sh, spsi * q - cpsi * sh}}};
      for (const auto& [cphi, sphi] : rulings) {
        // Sample i sits at y = y0 + (i + 0.5) dy with r affine in y, so it is affine in i in
        // every frame: p_C = p0 + i dp, and so is each occlusion ray.
        const Eigen::Vector3d p0 =
            pc.R_C_S * Eigen::Vector3d(r_first * cphi, y_first, c.depth_ratio * r_first * sphi) +
            pc.t_C_S;
        const Eigen::Vector3d dp =
            pc.R_C_S * Eigen::Vector3d(dr * cphi, dy, c.depth_ratio * dr * sphi);
        for (int i = 0; i < n; ++i) {
          const double x = p0.x() + i * dp.x(), y = p0.y() + i * dp.y(), z = p0.z() + i * dp.z();
          const double inv_z = 1.0 / std::max(z, kNearPlaneM);
          ruling.z[i] = z;
          ruling.u[i] = static_cast<float>(fx * (x - eye_C.x()) * inv_z + cx);
          ruling.v[i] = static_cast<float>(fy * y * inv_z + cy);
          ruling.hidden[i] = z <= kNearPlaneM;  // not emitted either way
        }
        total += n;
        if (occluder_count > 0) {
          const Eigen::Vector3d rel0 = p0 - eye_C;
          ruling.l0 = rel0.squaredNorm();
          ruling.l1 = 2.0 * rel0.dot(dp);
          ruling.l2 = dp.squaredNorm();
          const double z_far = std::max(ruling.z[0], ruling.z[n - 1]);
          // The image of the ruling is the segment between its end samples when both are in
          // front; otherwise keep every occluder and let the per-sample test decide.
          const bool in_front = ruling.z[0] > kNearPlaneM && ruling.z[n - 1] > kNearPlaneM;
          const Eigen::Vector2f px_first(ruling.u[0], ruling.v[0]);
          const Eigen::Vector2f px_last(ruling.u[n - 1], ruling.v[n - 1]);
          for (int o = 0; o < occluder_count; ++o) {
            const PlacedCone& oc = placed[occluders[o]];
            const Capsule2& capsule = capsules[occluders[o]];
            if (oc.z_min > z_far) continue;
            if (in_front && !segment_may_touch(capsule, px_first, px_last)) continue;
            // Occluder by occluder over the samples keeps its constants in registers; a sample
            // is hidden iff some occluder hides it, so the order is free. The ray polynomials
            // are only set up once a sample passes the cheap gates.
            const Capsule2 cap = capsule;
            const double z_min = oc.z_min;
            RayTest ray;
            bool ray_ready = false;
            for (int i = 0; i < n; ++i) {
              if (ruling.hidden[i] || z_min > ruling.z[i] ||
                  !cap.contains(Eigen::Vector2f(ruling.u[i], ruling.v[i]))) {
                continue;
              }
              if (!ray_ready) {
                ray.set(oc, k, p0, dp);
                ray_ready = true;
              }
              ruling.hidden[i] = ray.hides(ruling, i);
            }
          }
        }
        for (int i = 0; i < n; ++i) {
          if (ruling.hidden[i]) continue;
          if (count < CameraView::kMaxContourPoints) {
            view.contour[count] = Eigen::Vector2f(ruling.u[i], ruling.v[i]);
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
