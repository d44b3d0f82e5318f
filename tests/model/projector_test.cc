#include "model/projector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>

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
  const Projector projector(model_, rig_);
  const Pose pose = model_.pose(crossed_arms());
  const Eigen::Isometry3d T_W_C = rig_.T_W_C(0, 0);
  ModelView view;
  projector.project(pose, T_W_C, PartMask::kTorsoHead, view);
  for (int i = 0; i < view.cameras[0].contour_count; ++i) {
    const int s = view.cameras[0].contour_segment[i];
    EXPECT_TRUE(s == kTorsoSeg || s == kHeadSeg) << s;
  }
  EXPECT_GT(view.cameras[0].contour_count, 10);
  const Eigen::Vector2d head = rig_.project_left(T_W_C.inverse() * pose.joints[kHeadJoint]);
  EXPECT_NEAR(view.cameras[0].head.x(), head.x(), 1e-3);
  EXPECT_NEAR(view.cameras[0].head.y(), head.y(), 1e-3);
  const Eigen::Vector2d hand_r = rig_.project_right(T_W_C.inverse() * pose.hand_centre_r);
  EXPECT_NEAR(view.cameras[1].hand_r.x(), hand_r.x(), 1e-3);
  EXPECT_TRUE(view.head_W.isApprox(pose.joints[kHeadJoint]));
}

}  // namespace
}  // namespace hmc::model
