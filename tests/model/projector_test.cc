#include "model/projector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

namespace hmc::model {
namespace {

// Independent reference: dense samples of every cone's surface (sides and end caps) splatted
// into per-segment depth buffers. No contour formula is involved.
struct DenseRender {
  std::array<cv::Mat, kSegmentCount> depth;  // CV_32F, +inf where the segment is absent
};

DenseRender render_dense(const BodyModel& model, const StereoRig& rig, const Pose& pose,
                         const Eigen::Isometry3d& T_W_C, int camera) {
  DenseRender out;
  const cv::Size size = rig.processing_size();
  const Eigen::Isometry3d T_C_W = T_W_C.inverse();
  const double eye_x = camera == 0 ? 0.0 : rig.baseline_m();
  for (int s = 0; s < kSegmentCount; ++s) {
    cv::Mat d(size, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
    const Cone& c = model.cones()[s];
    const Eigen::Isometry3d T_C_S = T_C_W * pose.T_W_S[s];
    const auto splat = [&](const Eigen::Vector3d& p_S) {
      const Eigen::Vector3d p = T_C_S * p_S;
      if (p.z() <= 0.05) return;
      const int u = static_cast<int>(std::lround(rig.fx() * (p.x() - eye_x) / p.z() + rig.cx()));
      const int v = static_cast<int>(std::lround(rig.fy() * p.y() / p.z() + rig.cy()));
      if (u < 0 || v < 0 || u >= size.width || v >= size.height) return;
      float& z = d.at<float>(v, u);
      z = std::min(z, static_cast<float>(p.z()));
    };
    const int ns = 200, nphi = 480, nrad = 40;
    for (int i = 0; i <= ns; ++i) {
      const double y = c.y0 + (c.y1 - c.y0) * i / ns;
      const double r = c.r0 + (c.r1 - c.r0) * i / ns;
      for (int j = 0; j < nphi; ++j) {
        const double phi = 2 * M_PI * j / nphi;
        splat({r * std::cos(phi), y, c.depth_ratio * r * std::sin(phi)});
      }
    }
    for (const auto& [y, r] : {std::pair{c.y0, c.r0}, std::pair{c.y1, c.r1}}) {
      for (int k = 0; k <= nrad; ++k) {
        for (int j = 0; j < nphi; ++j) {
          const double phi = 2 * M_PI * j / nphi, rr = r * k / nrad;
          splat({rr * std::cos(phi), y, c.depth_ratio * rr * std::sin(phi)});
        }
      }
    }
    out.depth[s] = d;
  }
  return out;
}

// Distance (px) from every pixel to the silhouette boundary of one segment.
cv::Mat boundary_distance(const cv::Mat& depth) {
  cv::Mat mask = depth < std::numeric_limits<float>::infinity();
  // Close pin-holes the splatting leaves, then take the outline.
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, cv::Mat::ones(3, 3, CV_8U));
  cv::Mat eroded;
  cv::erode(mask, eroded, cv::Mat::ones(3, 3, CV_8U));
  cv::Mat boundary = mask & ~eroded;
  cv::Mat inv = ~boundary;
  cv::Mat dist;
  cv::distanceTransform(inv, dist, cv::DIST_L2, 3);
  return dist;
}

// The projector as first written (trigonometry per segment, a full ray test per sample and
// occluder): the reference the optimised project() must reproduce up to float rounding.
constexpr double kRefNearPlaneM = 0.05;
// A contour point closer than this to an occluder's surface along its ray is not hidden by it,
// so segments that merely touch at a joint do not erase each other's outlines.
constexpr double kRefOcclusionToleranceM = 0.01;

/// A segment's cone expressed in C for one call, with what the occlusion test needs.
struct RefPlacedCone {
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
struct RefCapsule2 {
  Eigen::Vector2f a = Eigen::Vector2f::Zero();
  Eigen::Vector2f ab = Eigen::Vector2f::Zero();
  float inv_ab2 = 0.0f;
  float radius2 = 0.0f;
  Eigen::Vector2f lo = Eigen::Vector2f::Zero();  ///< bounding box of the capsule, px
  Eigen::Vector2f hi = Eigen::Vector2f::Zero();
  bool all = false;  ///< unbounded (the segment reaches the near plane)
  bool overlaps(const RefCapsule2& o) const {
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
bool ref_blocks(const RefPlacedCone& pc, int k, const Eigen::Vector3d& b_C, double t_end) {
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

void reference_project(const Projector& projector, const ProjectorConfig& config, const Pose& pose,
                       const Eigen::Isometry3d& T_W_C, PartMask mask, ModelView& out) {
  const BodyModel& model = projector.model();
  const StereoRig& rig = projector.rig();
  const Eigen::Isometry3d T_C_W = T_W_C.inverse();
  std::array<RefPlacedCone, kSegmentCount> placed;
  for (int s = 0; s < kSegmentCount; ++s) {
    RefPlacedCone& pc = placed[s];
    pc.active = segment_in_mask(s, mask);
    if (!pc.active) continue;
    const Eigen::Isometry3d T_C_S = T_C_W * pose.T_W_S[s];
    pc.R_C_S = T_C_S.linear();
    pc.R_S_C = pc.R_C_S.transpose();
    pc.t_C_S = T_C_S.translation();
    pc.cone = &model.cones()[s];
    const Cone& c = *pc.cone;
    pc.inv_depth_ratio = 1.0 / c.depth_ratio;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d eye_C(k == 0 ? 0.0 : rig.baseline_m(), 0.0, 0.0);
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
  out.has_right = config.project_right;
  out.head_W = pose.face_skin;
  out.hand_l_W = pose.hand_centre_l;
  out.hand_r_W = pose.hand_centre_r;
  const Eigen::Vector3d head_C = T_C_W * out.head_W;
  const Eigen::Vector3d hand_l_C = T_C_W * out.hand_l_W;
  const Eigen::Vector3d hand_r_C = T_C_W * out.hand_r_W;

  const double fx = rig.fx(), fy = rig.fy(), cx = rig.cx(), cy = rig.cy();
  const int cameras = config.project_right ? 2 : 1;
  for (int k = 0; k < cameras; ++k) {
    CameraView& view = out.cameras[k];
    const Eigen::Vector3d eye_C(k == 0 ? 0.0 : rig.baseline_m(), 0.0, 0.0);
    const auto project = [&](const Eigen::Vector3d& p) -> Eigen::Vector2f {
      const double z = std::max(p.z(), kRefNearPlaneM);
      return {static_cast<float>(fx * (p.x() - eye_C.x()) / z + cx),
              static_cast<float>(fy * p.y() / z + cy)};
    };
    view.head = project(head_C);
    view.hand_l = project(hand_l_C);
    view.hand_r = project(hand_r_C);

    std::array<RefCapsule2, kSegmentCount> capsules;
    for (int s = 0; s < kSegmentCount; ++s) {
      const RefPlacedCone& pc = placed[s];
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
      sv.in_front = a.z() > kRefNearPlaneM && b.z() > kRefNearPlaneM;
      const double mid_z = 0.5 * (a.z() + b.z());
      sv.depth_m = static_cast<float>(mid_z);
      sv.half_width_px =
          static_cast<float>(fx * 0.5 * (c.r0 + c.r1) / std::max(mid_z, kRefNearPlaneM));
      RefCapsule2& capsule = capsules[s];
      const double near_z = std::min(a.z(), b.z()) - pc.r_max;
      if (near_z <= kRefNearPlaneM) {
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
      const RefPlacedCone& pc = placed[s];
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
      if (config.hidden_part_removal) {
        for (int j = 0; j < kSegmentCount; ++j) {
          if (j == s || !placed[j].active || placed[j].z_min > pc.z_max) continue;
          if (capsules[j].overlaps(capsules[s])) occluders[occluder_count++] = j;
        }
      }
      const int n = projector.samples_per_side(s);
      for (const double phi : {psi + half, psi - half}) {
        const double cphi = std::cos(phi), sphi = std::sin(phi);
        for (int i = 0; i < n; ++i) {
          const double y = c.y0 + (i + 0.5) / n * (c.y1 - c.y0);
          const double r = pc.alpha + pc.beta * y;
          const Eigen::Vector3d p_S(r * cphi, y, c.depth_ratio * r * sphi);
          const Eigen::Vector3d p_C = pc.R_C_S * p_S + pc.t_C_S;
          ++total;
          if (p_C.z() <= kRefNearPlaneM) continue;
          const Eigen::Vector2f px = project(p_C);
          bool hidden = false;
          double t_end = -1.0;  // computed on the first candidate occluder
          for (int o = 0; o < occluder_count && !hidden; ++o) {
            const int j = occluders[o];
            if (placed[j].z_min > p_C.z() || !capsules[j].contains(px)) continue;
            if (t_end < 0.0) {
              t_end = std::max(0.0, 1.0 - kRefOcclusionToleranceM / (p_C - eye_C).norm());
            }
            hidden = t_end > 0.0 && ref_blocks(placed[j], k, p_C, t_end);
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

class ProjectorTest : public ::testing::Test {
 protected:
  ProjectorTest() : rig_(default_stereo_calibration(), cv::Size(640, 480)) {}
  BodyModel model_;
  StereoRig rig_;

  State crossed_arms() const {
    State x = model_.neutral_state(2.2);
    x[kTorsoYaw] = 0.25;
    x[kShoulderLFlex] = 0.5;
    x[kShoulderRFlex] = 0.6;
    x[kShoulderLRot] = 1.0;
    x[kShoulderRRot] = 1.1;
    x[kElbowL] = 1.7;
    x[kElbowR] = 1.6;
    return x;
  }
};

TEST_F(ProjectorTest, ContourPointsLieOnEachConesSilhouetteBoundary) {
  ProjectorConfig config;
  config.hidden_part_removal = false;
  config.project_right = true;  // both cameras are checked
  const Projector projector(model_, rig_, config);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0, on_boundary = 0;
  for (int trial = 0; trial < 3; ++trial) {
    State x = model_.neutral_state(1.8 + trial * 0.5);
    for (int i = kTorsoYaw; i < kStateDim; ++i) x[i] += 0.5 * u(rng);
    model_.limits().clamp(x);
    const Pose pose = model_.pose(x);
    const Eigen::Isometry3d T_W_C = rig_.T_W_C(0, 0);
    ModelView view;
    projector.project(pose, T_W_C, PartMask::kFullBody, view);
    for (int cam = 0; cam < 2; ++cam) {
      const DenseRender dense = render_dense(model_, rig_, pose, T_W_C, cam);
      std::array<cv::Mat, kSegmentCount> dist;
      for (int s = 0; s < kSegmentCount; ++s) dist[s] = boundary_distance(dense.depth[s]);
      const CameraView& v = view.cameras[cam];
      EXPECT_EQ(v.contour_count, v.contour_total);  // nothing removed in this mode
      for (int i = 0; i < v.contour_count; ++i) {
        const int px = static_cast<int>(std::lround(v.contour[i].x()));
        const int py = static_cast<int>(std::lround(v.contour[i].y()));
        if (px < 2 || py < 2 || px >= 638 || py >= 478) continue;
        ++checked;
        if (dist[v.contour_segment[i]].at<float>(py, px) <= 1.5f) ++on_boundary;
      }
    }
  }
  ASSERT_GT(checked, 400);
  EXPECT_GE(on_boundary, checked * 99 / 100) << on_boundary << " of " << checked;
}

TEST_F(ProjectorTest, HiddenPartRemovalAgreesWithDenseRendering) {
  const Projector with(model_, rig_);
  ProjectorConfig all_config;
  all_config.hidden_part_removal = false;
  const Projector without(model_, rig_, all_config);
  const Pose pose = model_.pose(crossed_arms());
  const Eigen::Isometry3d T_W_C = rig_.T_W_C(0, 0);
  ModelView visible, all;
  with.project(pose, T_W_C, PartMask::kFullBody, visible);
  without.project(pose, T_W_C, PartMask::kFullBody, all);
  const DenseRender dense = render_dense(model_, rig_, pose, T_W_C, 0);
  const CameraView& va = all.cameras[0];
  const CameraView& vv = visible.cameras[0];
  int agree = 0, hidden_truth = 0, hidden_found = 0, ambiguous = 0;
  int j = 0;  // visible points are a subsequence of all points, bit-identical
  for (int i = 0; i < va.contour_count; ++i) {
    const bool kept = j < vv.contour_count && vv.contour[j] == va.contour[i];
    if (kept) ++j;
    const int s = va.contour_segment[i];
    const int px = static_cast<int>(std::lround(va.contour[i].x()));
    const int py = static_cast<int>(std::lround(va.contour[i].y()));
    // The point's own depth: nearest sample of its segment around its pixel.
    float own = std::numeric_limits<float>::infinity();
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx)
        own = std::min(own, dense.depth[s].at<float>(py + dy, px + dx));
    }
    // Same rule as the projector: an occluder must be more than ~1 cm nearer. Occluded at the pixel
    // and its 8 neighbours, or at none of them; a point on an occluder's rasterised edge is
    // ambiguous at this resolution and not scored.
    int occluded_pixels = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        for (int o = 0; o < kSegmentCount; ++o) {
          if (o != s && dense.depth[o].at<float>(py + dy, px + dx) < own - 0.012f) {
            ++occluded_pixels;
            break;
          }
        }
      }
    }
    // Where another segment's surface is within 1.5 cm of the point (segments meeting at a
    // joint) the answer hangs on millimetres the dense rendering cannot resolve.
    bool contact = false;
    for (int o = 0; o < kSegmentCount; ++o) {
      if (o != s && std::abs(dense.depth[o].at<float>(py, px) - own) < 0.015f) contact = true;
    }
    if (contact || (occluded_pixels != 0 && occluded_pixels != 9)) {
      ++ambiguous;
      continue;
    }
    const bool occluded = occluded_pixels == 9;
    hidden_truth += occluded;
    hidden_found += !kept;
    agree += (occluded == !kept);
  }
  EXPECT_EQ(j, vv.contour_count);
  ASSERT_GT(hidden_truth, 15) << "the crossed-arm pose should hide a good part of the outline";
  const int scored = va.contour_count - ambiguous;
  EXPECT_LT(ambiguous, va.contour_count / 5);
  EXPECT_GE(agree, scored * 97 / 100) << agree << " of " << scored << " (hidden: truth "
                                      << hidden_truth << ", found " << hidden_found << ")";
}

TEST_F(ProjectorTest, TorsoHeadMaskProjectsOnlyThosePartsAndPointsMatchJoints) {
  ProjectorConfig config;
  config.project_right = true;  // the right camera's hand point is checked too
  const Projector projector(model_, rig_, config);
  const Pose pose = model_.pose(crossed_arms());
  const Eigen::Isometry3d T_W_C = rig_.T_W_C(0, 0);
  ModelView view;
  projector.project(pose, T_W_C, PartMask::kTorsoHead, view);
  for (int i = 0; i < view.cameras[0].contour_count; ++i) {
    const int s = view.cameras[0].contour_segment[i];
    EXPECT_TRUE(s == kTorsoSeg || s == kHeadSeg) << s;
  }
  EXPECT_GT(view.cameras[0].contour_count, 10);
  // The skin cues look for the face's skin, which sits below and in front of the head centre.
  EXPECT_GT((pose.face_skin - pose.joints[kHeadJoint]).norm(), 0.02);
  const Eigen::Vector2d head = rig_.project_left(T_W_C.inverse() * pose.face_skin);
  EXPECT_NEAR(view.cameras[0].head.x(), head.x(), 1e-3);
  EXPECT_NEAR(view.cameras[0].head.y(), head.y(), 1e-3);
  const Eigen::Vector2d hand_r = rig_.project_right(T_W_C.inverse() * pose.hand_centre_r);
  EXPECT_NEAR(view.cameras[1].hand_r.x(), hand_r.x(), 1e-3);
  EXPECT_TRUE(view.head_W.isApprox(pose.face_skin));
}

// The palm centres' visibility against the dense rendering: hidden iff the torso or head is
// nearer at the palm's pixel (and its neighbours) by more than the tolerance.
TEST_F(ProjectorTest, HandVisibilityAgreesWithDenseRendering) {
  const Projector projector(model_, rig_);
  const Eigen::Isometry3d T_W_C = rig_.T_W_C(0, 0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int scored = 0, agree = 0, hidden_truth = 0, visible_truth = 0;
  for (int trial = 0; trial < 60; ++trial) {
    // Arms anywhere, often behind the back or across the chest; the body faces the camera.
    State x = model_.neutral_state(2.2);
    x[kTorsoYaw] = -0.8 + 1.6 * u(rng);
    for (int i = kArmsPartitionBegin; i < kArmsPartitionEnd; ++i) {
      x[i] = model_.limits().min[i] + u(rng) * (model_.limits().max[i] - model_.limits().min[i]);
    }
    if (trial % 2 == 1) {
      // Both arms swung back and hanging close to the body: the palms sit behind the torso.
      for (const int flex : {kShoulderLFlex, kShoulderRFlex}) x[flex] = -0.9 + 0.5 * u(rng);
      for (const int abd : {kShoulderLAbd, kShoulderRAbd}) x[abd] = -0.3 + 0.3 * u(rng);
      for (const int elbow : {kElbowL, kElbowR}) x[elbow] = 0.3 * u(rng);
    }
    const Pose pose = model_.pose(x);
    ModelView view;
    projector.project(pose, T_W_C, PartMask::kFullBody, view);
    const DenseRender dense = render_dense(model_, rig_, pose, T_W_C, 0);
    const Eigen::Isometry3d T_C_W = T_W_C.inverse();
    for (const auto& [centre, visible] :
         {std::pair{pose.hand_centre_l, view.cameras[0].hand_l_visible},
          std::pair{pose.hand_centre_r, view.cameras[0].hand_r_visible}}) {
      const Eigen::Vector3d p_C = T_C_W * centre;
      const Eigen::Vector2d uv = rig_.project_left(p_C);
      const int px = static_cast<int>(std::lround(uv.x())),
                py = static_cast<int>(std::lround(uv.y()));
      if (px < 1 || py < 1 || px >= 639 || py >= 479) continue;
      int occluded = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          for (const int o : {static_cast<int>(kTorsoSeg), static_cast<int>(kHeadSeg)}) {
            if (dense.depth[o].at<float>(py + dy, px + dx) < p_C.z() - 0.012) {
              ++occluded;
              break;
            }
          }
        }
      }
      if (occluded != 0 && occluded != 9) continue;  // on the torso's rasterised rim
      ++scored;
      hidden_truth += occluded == 9;
      visible_truth += occluded == 0;
      agree += (occluded == 9) == !visible;
    }
  }
  ASSERT_GT(hidden_truth, 10) << "arms behind the back should hide some palms";
  ASSERT_GT(visible_truth, 30);
  EXPECT_GE(agree, scored * 98 / 100) << agree << " of " << scored;
}

TEST_F(ProjectorTest, FaceShowsToTheCameraOnlyWhenTurnedTowardsItAndInTheImage) {
  const Projector projector(model_, rig_);
  ProjectorConfig off_config;
  off_config.skin_visibility = false;
  const Projector off(model_, rig_, off_config);
  const Eigen::Isometry3d T_W_C = rig_.T_W_C(0, 0);
  const auto face = [&](const State& x, const Projector& p) {
    ModelView view;
    p.project(model_.pose(x), T_W_C, PartMask::kFullBody, view);
    return view.cameras[0];
  };
  State x = model_.neutral_state(2.2);
  EXPECT_TRUE(face(x, projector).face_visible);
  EXPECT_TRUE(face(x, projector).hand_l_visible);
  x[kTorsoYaw] = 1.2;  // 69 degrees: a three-quarter profile still shows a cheek
  EXPECT_TRUE(face(x, projector).face_visible);
  x[kTorsoYaw] = 1.6;  // 92 degrees: the back of the head
  EXPECT_FALSE(face(x, projector).face_visible);
  EXPECT_TRUE(face(x, off).face_visible) << "skin_visibility off keeps every part visible";
  // Bent over below the camera: the crown faces it.
  x = model_.lean_keeping_head(model_.neutral_state(2.2), 1.45);
  x[kTorsoY] += 0.6;
  EXPECT_FALSE(face(x, projector).face_visible);
  // Walked out of the image sideways: nothing can show skin.
  x = model_.neutral_state(2.2);
  x[kTorsoX] = 2.5;
  const CameraView out = face(x, projector);
  EXPECT_FALSE(out.face_visible);
  EXPECT_FALSE(out.hand_l_visible);
  EXPECT_FALSE(out.hand_r_visible);
}

// Sample i of the contour sequence is kept iff it appears in `visible`, which is a subsequence
// of `all` (both from one projector, so kept points are bit-identical).
std::vector<bool> kept_mask(const CameraView& all, const CameraView& visible) {
  std::vector<bool> kept(all.contour_count, false);
  int j = 0;
  for (int i = 0; i < all.contour_count; ++i) {
    if (j < visible.contour_count && visible.contour[j] == all.contour[i] &&
        visible.contour_segment[j] == all.contour_segment[i]) {
      kept[i] = true;
      ++j;
    }
  }
  EXPECT_EQ(j, visible.contour_count);
  return kept;
}

TEST_F(ProjectorTest, MatchesTheReferenceImplementationOnRandomPoses) {
  ProjectorConfig hpr_config;
  hpr_config.project_right = true;  // both cameras are compared
  ProjectorConfig all_config;
  all_config.hidden_part_removal = false;
  all_config.project_right = true;
  const Projector fast_hpr(model_, rig_, hpr_config);
  const Projector fast_all(model_, rig_, all_config);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int points = 0, visible = 0, flips = 0, poses = 0, near_plane_poses = 0;
  double max_err_px = 0.0;
  for (int trial = 0; trial < 600; ++trial) {
    // Thirds: general random poses, noisy crossed arms, and bodies so close that parts reach
    // the near plane (arms flexed towards the camera).
    State x;
    if (trial % 3 == 0) {
      x = model_.neutral_state(1.2 + 2.5 * (0.5 + 0.5 * u(rng)));
      for (int i = kTorsoYaw; i < kStateDim; ++i) x[i] += 0.8 * u(rng);
    } else if (trial % 3 == 1) {
      x = crossed_arms();
      x[2] = 1.0 + 1.5 * (0.5 + 0.5 * u(rng));
      for (int i = kTorsoYaw; i < kStateDim; ++i) x[i] += 0.25 * u(rng);
    } else {
      x = model_.neutral_state(0.25 + 0.35 * (0.5 + 0.5 * u(rng)));
      x[kShoulderLFlex] = 1.4 + 0.3 * u(rng);
      x[kShoulderRFlex] = 1.4 + 0.3 * u(rng);
      for (int i = kTorsoYaw; i < kStateDim; ++i) x[i] += 0.3 * u(rng);
    }
    x[0] += 0.3 * u(rng);
    x[1] += 0.2 * u(rng);
    model_.limits().clamp(x);
    const Pose pose = model_.pose(x);
    const Eigen::Isometry3d T_W_C = rig_.T_W_C(0.2 * u(rng), 0.1 * u(rng));
    for (const PartMask mask : {PartMask::kFullBody, PartMask::kTorsoHead}) {
      ModelView fast_v, fast_a, ref_v, ref_a;
      fast_hpr.project(pose, T_W_C, mask, fast_v);
      fast_all.project(pose, T_W_C, mask, fast_a);
      reference_project(fast_hpr, hpr_config, pose, T_W_C, mask, ref_v);
      reference_project(fast_all, all_config, pose, T_W_C, mask, ref_a);
      ++poses;
      bool near_plane = false;
      for (int cam = 0; cam < 2; ++cam) {
        const CameraView& fa = fast_a.cameras[cam];
        const CameraView& ra = ref_a.cameras[cam];
        // Every sample in the same order with the same segment; near-plane samples are the
        // only ones dropped without hidden-part removal.
        ASSERT_EQ(fa.contour_total, ra.contour_total);
        ASSERT_EQ(fast_v.cameras[cam].contour_total, ra.contour_total);
        ASSERT_EQ(fa.contour_count, ra.contour_count);
        near_plane |= fa.contour_count < fa.contour_total;
        for (int i = 0; i < fa.contour_count; ++i) {
          ASSERT_EQ(fa.contour_segment[i], ra.contour_segment[i]);
          max_err_px = std::max(max_err_px, (fa.contour[i] - ra.contour[i]).cast<double>().norm());
        }
        const std::vector<bool> fast_kept = kept_mask(fa, fast_v.cameras[cam]);
        const std::vector<bool> ref_kept = kept_mask(ra, ref_v.cameras[cam]);
        for (int i = 0; i < fa.contour_count; ++i) flips += fast_kept[i] != ref_kept[i];
        points += fa.contour_count;
        visible += fast_v.cameras[cam].contour_count;
        for (int s = 0; s < kSegmentCount; ++s) {
          const SegmentView& f = fast_v.cameras[cam].segments[s];
          const SegmentView& r = ref_v.cameras[cam].segments[s];
          ASSERT_EQ(f.in_front, r.in_front);
          if (!segment_in_mask(s, mask)) continue;
          EXPECT_NEAR((f.a - r.a).norm(), 0.0, 1e-3);
          EXPECT_NEAR((f.b - r.b).norm(), 0.0, 1e-3);
          EXPECT_NEAR(f.half_width_px, r.half_width_px, 1e-3);
          EXPECT_EQ(f.depth_m, r.depth_m);
        }
        EXPECT_NEAR((fast_v.cameras[cam].head - ref_v.cameras[cam].head).norm(), 0.0, 1e-3);
        EXPECT_NEAR((fast_v.cameras[cam].hand_l - ref_v.cameras[cam].hand_l).norm(), 0.0, 1e-3);
        EXPECT_NEAR((fast_v.cameras[cam].hand_r - ref_v.cameras[cam].hand_r).norm(), 0.0, 1e-3);
      }
      near_plane_poses += near_plane;
    }
  }
  EXPECT_LT(max_err_px, 1e-3);
  // Hidden-or-not may only differ where a sample sits on an occlusion boundary to within
  // rounding; none did when this was written.
  EXPECT_LE(flips, points / 10000) << flips << " of " << points;
  EXPECT_GT(near_plane_poses, 50) << "the close poses should reach the near plane";
  EXPECT_LT(visible, points * 95 / 100) << "the poses should hide a fair part of the outline";
  RecordProperty("poses", poses);
  RecordProperty("samples", points);
  RecordProperty("visibility_flips", flips);
  RecordProperty("max_error_px", std::to_string(max_err_px));
}

}  // namespace
}  // namespace hmc::model
