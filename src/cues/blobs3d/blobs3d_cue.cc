#include "cues/blobs3d/blobs3d_cue.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/rounding.h"

namespace hmc::cues {
namespace {

struct Candidate {
  float cost = 0.0f;
  int left = -1;
  int right = -1;
};

constexpr int kMaxRefineSamples = 400;
constexpr int kMaxRefineShifts = 201;

/// Disparity of the left blob `box` (its pixels set in `mask`) refined around `d0` within
/// [d_lo, d_hi]: the integer shift minimising the zero-mean SAD of the left grey pixels against
/// the right row, then a V through its neighbours. The zero mean absorbs a gain
/// difference between the cameras. Returns d0 when too few pixels can be compared.
double refine_disparity(const cv::Mat& grey_l, const cv::Mat& grey_r, const cv::Mat& mask,
                        const cv::Rect& box, double d0, double search, double d_lo, double d_hi) {
  const cv::Rect b = box & cv::Rect(0, 0, mask.cols, mask.rows);
  if (b.area() <= 0) return d0;
  // A stride keeps large blobs at about kMaxRefineSamples pixels.
  const int step =
      std::max(1, static_cast<int>(std::ceil(std::sqrt(b.area() / double{kMaxRefineSamples}))));
  const int lo = static_cast<int>(std::ceil(std::max(d_lo, d0 - search)));
  const int hi = std::min(static_cast<int>(std::floor(std::min(d_hi, d0 + search))),
                          lo + kMaxRefineShifts - 1);
  if (hi - lo < 2) return d0;
  std::array<double, kMaxRefineShifts> cost;
  int best = -1;
  for (int d = lo; d <= hi; ++d) {
    // Calls f(left, right) for each sampled mask pixel with a partner at this shift.
    const auto for_each_sample = [&](auto&& f) {
      for (int y = b.y; y < b.y + b.height; y += step) {
        const uint8_t* m = mask.ptr<uint8_t>(y);
        const uint8_t* l = grey_l.ptr<uint8_t>(y);
        const uint8_t* r = grey_r.ptr<uint8_t>(y);
        for (int x = b.x; x < b.x + b.width; x += step) {
          if (m[x] == 0 || x - d < 0 || x - d >= grey_r.cols) continue;
          f(l[x], r[x - d]);
        }
      }
    };
    // Two passes over the samples: the means, then the zero-mean absolute differences.
    double sum_l = 0.0, sum_r = 0.0;
    int n = 0;
    for_each_sample([&](int l, int r) {
      sum_l += l;
      sum_r += r;
      ++n;
    });
    double& c = cost[d - lo];
    c = std::numeric_limits<double>::infinity();
    if (n < 8) continue;
    const double offset = (sum_l - sum_r) / n;
    double sad = 0.0;
    for_each_sample([&](int l, int r) { sad += std::abs(l - r - offset); });
    c = sad / n;
    if (best < 0 || c < cost[best - lo]) best = d;
  }
  if (best < 0) return d0;
  if (best == lo || best == hi) return best;
  // SAD grows about linearly with the shift, so the sub-pixel step fits a symmetric V
  // (equiangular line fit) rather than a parabola, which would pull towards the integer.
  const double cm = cost[best - 1 - lo], c0 = cost[best - lo], cp = cost[best + 1 - lo];
  const double rise = std::max(cm, cp) - c0;
  if (!std::isfinite(rise) || rise <= 1e-9) return best;
  return best + std::clamp(0.5 * (cm - cp) / rise, -0.5, 0.5);
}

/// Median block-matching disparity (CV_16S, 1/16 px, <= 0 = none) over the skin pixels of
/// `mask` in `box`, px; nothing when under `min_fraction` of the sampled skin pixels have one.
std::optional<double> median_block_disparity(const cv::Mat& disparity, const cv::Mat& mask,
                                             const cv::Rect& box, double min_fraction) {
  constexpr int kMaxSamples = 512;
  const cv::Rect b = box & cv::Rect(0, 0, mask.cols, mask.rows);
  if (b.area() <= 0) return std::nullopt;
  const int step =
      std::max(1, static_cast<int>(std::ceil(std::sqrt(b.area() / double{kMaxSamples}))));
  std::array<int16_t, kMaxSamples + 64> values;
  int n = 0, skin = 0;
  for (int y = b.y; y < b.y + b.height; y += step) {
    const uint8_t* m = mask.ptr<uint8_t>(y);
    const int16_t* d = disparity.ptr<int16_t>(y);
    for (int x = b.x; x < b.x + b.width && n < static_cast<int>(values.size()); x += step) {
      if (m[x] == 0) continue;
      ++skin;
      if (d[x] > 0) values[n++] = d[x];
    }
  }
  if (n < 8 || n < min_fraction * skin) return std::nullopt;
  std::nth_element(values.begin(), values.begin() + n / 2, values.begin() + n);
  return values[n / 2] / 16.0;
}

// The left-image pixel p_C (C, m; z > 0) projects to, rounded.
cv::Point left_pixel(const model::StereoRig& rig, const Eigen::Vector3d& p_C) {
  const Eigen::Vector2d uv = rig.project_left(p_C);
  return {round_to_int(uv.x()), round_to_int(uv.y())};
}

// The block-matching depth at pixel p, m, or nothing outside the map or where it found no match.
std::optional<double> map_depth(const Blobs3DMeasurement& m, cv::Point p) {
  if (p.x < 0 || p.y < 0 || p.x >= m.disparity.cols || p.y >= m.disparity.rows) {
    return std::nullopt;
  }
  const int16_t d16 = m.disparity.at<int16_t>(p.y, p.x);
  if (d16 <= 0) return std::nullopt;
  if (static_cast<size_t>(d16) < m.depth_of_disparity16.size()) return m.depth_of_disparity16[d16];
  return m.fx_baseline * 16.0 / d16;
}

}  // namespace

Blobs3DPrepare::Blobs3DPrepare(const SkinModel& model, const model::StereoRig& rig,
                               const Blobs3DConfig& config, const SkinAdaptationConfig& adapt)
    : skin_(model, adapt),
      rig_(rig),
      config_(config),
      detectors_{SkinBlobDetector(config.blobs), SkinBlobDetector(config.blobs)},
      motion_(config.motion) {
  config_.validate();
  config_.match.validate();
  if (config_.use_face_detector) face_ = std::make_unique<FaceDetector>(config_.face);
  if (config_.body_depth) {
    const int disparities = (config_.body_depth_disparities + 15) / 16 * 16;
    block_matcher_ = cv::StereoBM::create(disparities, config_.body_depth_block_px | 1);
    // Textureless skin and walls give no reliable match; drop them rather than guess.
    block_matcher_->setTextureThreshold(10);
    block_matcher_->setUniquenessRatio(10);
  }
}

void Blobs3DPrepare::process(const PreprocessedFrame& in, Blobs3DMeasurement& out,
                             const SkinMeasurement* left_skin) {
  check_preprocessed(in, "3d (3D skin blobs)", rig_.processing_size());
  out.valid = false;
  out.truncate_m = static_cast<float>(config_.truncate_m);
  out.hidden_part_m = static_cast<float>(config_.hidden_part_m);
  out.head_hand_area_m2 = static_cast<float>(config_.head_hand_area_m2);
  const cv::Mat* colour[2] = {&in.left, &in.right};
  for (int k = 0; k < 2; ++k) {
    if (k == 0 && left_skin != nullptr) {
      left_skin->probability.copyTo(out.probability[0]);
      left_skin->mask.copyTo(out.mask[0]);
      out.blobs[0] = left_skin->blobs;
      continue;
    }
    skin_.back_project(*colour[k], out.probability[k]);
    detectors_[k].process(out.probability[k], *colour[k], out.mask[k], out.blobs[k]);
  }
  // The block-matching map first: match_and_triangulate checks each blob's depth against it.
  if (block_matcher_) {
    block_matcher_->compute(in.grey_left, in.grey_right, out.disparity);
    out.fx_baseline = rig_.fx() * rig_.baseline_m();
    // The same expression as map_depth's fallback, so the table changes no bit.
    out.depth_of_disparity16.resize(16 * static_cast<size_t>(block_matcher_->getNumDisparities()) +
                                    1);
    for (size_t d = 1; d < out.depth_of_disparity16.size(); ++d) {
      out.depth_of_disparity16[d] = out.fx_baseline * 16.0 / static_cast<int16_t>(d);
    }
  } else {
    out.disparity.release();
  }
  match_and_triangulate(in, out);
  if (config_.min_moving_fraction > 0.0) {
    motion_.process(in.grey_left, in.t_left_ns, out.motion);
    measure_motion(out);
  }
  find_faces(in.grey_left, out);
  label(in.T_W_C, out);
  out.valid = true;
}

void segment_axes(const model::BodyModel& body, const model::Pose& pose,
                  const Eigen::Isometry3d& T_C_W, model::PartMask mask, SegmentAxes& out) {
  for (int s = 0; s < model::kSegmentCount; ++s) {
    SegmentAxis& axis = out[s];
    axis.active = model::segment_in_mask(s, mask);
    if (!axis.active) continue;
    const model::Cone& c = body.cones()[s];
    const Eigen::Isometry3d T_C_S = T_C_W * pose.T_W_S[s];
    axis.a_C = T_C_S * Eigen::Vector3d(0.0, c.y0, 0.0);
    axis.b_C = T_C_S * Eigen::Vector3d(0.0, c.y1, 0.0);
    // The cross-section is an ellipse of semi-axes r (segment x) and depth_ratio r (segment z):
    // its extent towards the camera depends on the view direction within that plane.
    const Eigen::Vector3d view_S = T_C_S.linear().transpose() * (0.5 * (axis.a_C + axis.b_C));
    const double planar = std::hypot(view_S.x(), view_S.z());
    double factor = 1.0;
    if (planar > 1e-9) {
      factor = std::hypot(view_S.x() / planar, c.depth_ratio * view_S.z() / planar);
    }
    axis.r_a = factor * c.r0;
    axis.r_b = factor * c.r1;
    // Two more sample columns on the surface half a semi-axis either side of the axis, on the
    // side that faces the camera: the axis alone does not see the torso turn.
    const double facing = view_S.z() > 0.0 ? -1.0 : 1.0;
    axis.side_C = 0.5 * T_C_S.linear().col(0);
    axis.front_C = facing * std::sqrt(0.75) * c.depth_ratio * T_C_S.linear().col(2);
    axis.x_a = c.r0;
    axis.x_b = c.r1;
  }
}

std::optional<float> body_depth_score(const SegmentAxes& axes, const model::StereoRig& rig,
                                      const Blobs3DMeasurement& m, double truncate_m) {
  if (m.disparity.empty()) return std::nullopt;
  constexpr int kSamples = 5;
  double sum = 0.0;
  int n = 0;
  for (const SegmentAxis& s : axes) {
    if (!s.active) continue;
    for (int k = 0; k < kSamples; ++k) {
      const double t = (k + 0.5) / kSamples;
      const Eigen::Vector3d p = s.a_C + t * (s.b_C - s.a_C);
      const double x_semi = s.x_a + t * (s.x_b - s.x_a);
      // The axis sample (its surface a radius nearer) and the two off-axis surface points.
      const std::array<Eigen::Vector3d, 3> points{p, p + x_semi * (s.front_C + s.side_C),
                                                  p + x_semi * (s.front_C - s.side_C)};
      const std::array<double, 3> nearer{s.r_a + t * (s.r_b - s.r_a), 0.0, 0.0};
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3d& q = points[j];
        if (q.z() < 0.1) continue;
        const std::optional<double> measured = map_depth(m, left_pixel(rig, q));
        if (!measured) continue;
        sum += std::min(std::abs(q.z() - nearer[j] - *measured), truncate_m);
        ++n;
      }
    }
  }
  if (n < 4) return std::nullopt;
  return static_cast<float>(sum / n);
}

std::optional<double> measured_depth_along(const Eigen::Vector3d& a_C, const Eigen::Vector3d& b_C,
                                           const model::StereoRig& rig,
                                           const Blobs3DMeasurement& m) {
  if (m.disparity.empty()) return std::nullopt;
  constexpr int kPoints = 7;
  std::array<double, kPoints> depth{};
  int n = 0;
  for (int k = 0; k < kPoints; ++k) {
    const Eigen::Vector3d q = a_C + (k + 0.5) / kPoints * (b_C - a_C);
    if (q.z() < 0.1) continue;
    if (const std::optional<double> d = map_depth(m, left_pixel(rig, q))) depth[n++] = *d;
  }
  if (n < 3) return std::nullopt;
  std::nth_element(depth.begin(), depth.begin() + n / 2, depth.begin() + n);
  return depth[n / 2];
}

bool behind_scene(const Eigen::Vector3d& p_C, double front_z_m, const model::StereoRig& rig,
                  const Blobs3DMeasurement& m, double margin_m) {
  if (m.disparity.empty() || p_C.z() < 0.1) return false;
  const cv::Point centre = left_pixel(rig, p_C);
  const double nearest_allowed = std::min(p_C.z(), front_z_m) - margin_m;
  int valid = 0, nearer = 0;
  for (int dv = -4; dv <= 4; dv += 2) {
    for (int du = -4; du <= 4; du += 2) {
      const std::optional<double> d = map_depth(m, centre + cv::Point(du, dv));
      if (!d) continue;
      ++valid;
      if (*d < nearest_allowed) ++nearer;
    }
  }
  return valid >= 5 && nearer * 5 >= valid * 3;
}

void Blobs3DPrepare::match_and_triangulate(const PreprocessedFrame& in,
                                           Blobs3DMeasurement& out) const {
  const Eigen::Isometry3d& T_W_C = in.T_W_C;
  const StereoMatchConfig& mc = config_.match;
  const double fb = rig_.fx() * rig_.baseline_m();
  const double d_min = fb / mc.max_depth_m;
  const double d_max = fb / mc.min_depth_m;
  const double log_ratio = std::log(mc.max_area_ratio);
  // At most 16 x 16 pairs: a fixed array keeps this allocation-free.
  std::array<Candidate, SkinBlobs::kMaxBlobs * SkinBlobs::kMaxBlobs> candidates;
  int n = 0;
  const SkinBlobs& L = out.blobs[0];
  const SkinBlobs& R = out.blobs[1];
  for (int i = 0; i < L.count; ++i) {
    const SkinBlob& a = L.blobs[i];
    for (int j = 0; j < R.count; ++j) {
      const SkinBlob& b = R.blobs[j];
      const double dy = std::abs(a.centroid.y() - b.centroid.y());
      const double dy_tol =
          std::max(mc.epipolar_tolerance_px, 0.2 * 0.5 * (a.box.height + b.box.height));
      if (dy > dy_tol) continue;
      const double disparity = a.centroid.x() - b.centroid.x();
      if (disparity < d_min || disparity > d_max) continue;
      const double ratio = std::abs(std::log(a.area / b.area));
      if (ratio > log_ratio) continue;
      const double chroma = (a.chroma - b.chroma).norm();
      if (chroma > mc.max_chroma_distance) continue;
      const double cost = dy / dy_tol + ratio / std::max(log_ratio, 1e-6) +
                          chroma / std::max(mc.max_chroma_distance, 1e-6);
      candidates[n++] = {static_cast<float>(cost), i, j};
    }
  }
  std::sort(candidates.begin(), candidates.begin() + n, [](const Candidate& x, const Candidate& y) {
    // Ties broken by index so the result never depends on sort stability.
    if (x.cost != y.cost) return x.cost < y.cost;
    if (x.left != y.left) return x.left < y.left;
    return x.right < y.right;
  });
  std::array<bool, SkinBlobs::kMaxBlobs> used_l{}, used_r{};
  out.point_count = 0;
  for (int c = 0; c < n && out.point_count < Blobs3DMeasurement::kMaxPoints; ++c) {
    const Candidate& cand = candidates[c];
    if (used_l[cand.left] || used_r[cand.right]) continue;
    used_l[cand.left] = used_r[cand.right] = true;
    const SkinBlob& a = L.blobs[cand.left];
    const SkinBlob& b = R.blobs[cand.right];
    // Rectified pair: triangulate at the mean row so row noise does not bias depth.
    const double y = 0.5 * (a.centroid.y() + b.centroid.y());
    double disparity = a.centroid.x() - b.centroid.x();
    if (mc.refine_disparity_px > 0.0) {
      disparity = refine_disparity(in.grey_left, in.grey_right, out.mask[0], a.box, disparity,
                                   mc.refine_disparity_px, d_min, d_max);
    }
    if (mc.check_block_matching && !out.disparity.empty()) {
      const std::optional<double> dense =
          median_block_disparity(out.disparity, out.mask[0], a.box, mc.min_block_fraction);
      if (dense && std::abs(*dense - disparity) >
                       std::max(mc.block_tolerance_px, mc.block_tolerance * *dense)) {
        disparity = mc.refine_disparity_px > 0.0
                        ? refine_disparity(in.grey_left, in.grey_right, out.mask[0], a.box, *dense,
                                           mc.refine_disparity_px, d_min, d_max)
                        : *dense;
      }
    }
    Blob3D& p = out.points[out.point_count];
    p.p_C = rig_.triangulate({a.centroid.x(), y}, {a.centroid.x() - disparity, y});
    p.p_W = T_W_C * p.p_C;
    const double z = p.p_C.z();
    p.metric_area_m2 =
        static_cast<float>(0.5 * (a.area + b.area) * z * z / (rig_.fx() * rig_.fy()));
    p.has_ends = false;
    if (config_.hand_at_blob_ends && z > 0.0) {
      const double offset_px =
          std::max(0.0, a.half_length_px - config_.hand_inset_m * rig_.fx() / z);
      // A face joined by a hand held in front of it spans two depths (15-45 cm apart); the
      // blob's one disparity puts both ends between them, so each end gets its own.
      const bool joined = out.may_hold_hand(p.metric_area_m2) && mc.refine_disparity_px > 0.0;
      // Ends closer than this to the centroid are the same hand for the cue (2 cm).
      if (offset_px * z / rig_.fx() > 0.02) {
        for (int e = 0; e < 2; ++e) {
          const Eigen::Vector2d end =
              a.centroid.cast<double>() + (e == 0 ? offset_px : -offset_px) * a.axis.cast<double>();
          const double end_y = end.y() + (y - a.centroid.y());
          double end_disparity = disparity;
          if (joined) {
            const int half = std::max(4, static_cast<int>(std::ceil(a.half_width_px)));
            const cv::Rect around(static_cast<int>(std::lround(end.x())) - half,
                                  static_cast<int>(std::lround(end.y())) - half, 2 * half + 1,
                                  2 * half + 1);
            end_disparity =
                refine_disparity(in.grey_left, in.grey_right, out.mask[0], around & a.box,
                                 disparity, mc.refine_disparity_px, d_min, d_max);
          }
          p.ends_W[e] =
              T_W_C * rig_.triangulate({end.x(), end_y}, {end.x() - end_disparity, end_y});
        }
        p.has_ends = true;
      }
    }
    p.moving_fraction = 1.0f;  // until measure_motion says otherwise
    p.left = cand.left;
    p.right = cand.right;
    ++out.point_count;
  }
}

void Blobs3DPrepare::measure_motion(Blobs3DMeasurement& out) const {
  const cv::Mat& skin = out.mask[0];
  for (int i = 0; i < out.point_count; ++i) {
    Blob3D& p = out.points[i];
    // Only blobs that could be a head or hand are counted (a floor blob is thousands of pixels).
    if (p.metric_area_m2 < config_.min_metric_area_m2 ||
        p.metric_area_m2 > config_.max_metric_area_m2) {
      continue;
    }
    const cv::Rect box = out.blobs[0].blobs[p.left].box & cv::Rect(0, 0, skin.cols, skin.rows);
    int pixels = 0, moving = 0;
    for (int y = box.y; y < box.y + box.height; ++y) {
      const uint8_t* s = skin.ptr<uint8_t>(y);
      const uint8_t* m = out.motion.ptr<uint8_t>(y);
      for (int x = box.x; x < box.x + box.width; ++x) {
        if (s[x] == 0) continue;
        ++pixels;
        if (m[x] != 0) ++moving;
      }
    }
    p.moving_fraction = pixels > 0 ? static_cast<float>(moving) / pixels : 0.0f;
  }
}

void Blobs3DPrepare::find_faces(const cv::Mat& grey, Blobs3DMeasurement& out) {
  out.faces.count = 0;
  if (!face_) return;
  if (!config_.face_on_skin_blobs_only) {
    face_->process(grey, out.faces);
    return;
  }
  std::array<bool, Blobs3DMeasurement::kMaxPoints> searched{};
  for (int k = 0; k < config_.face_candidates; ++k) {
    int best = -1;
    for (int i = 0; i < out.point_count; ++i) {
      if (searched[i] || !plausible(out.points[i])) continue;
      if (best < 0 || out.points[i].metric_area_m2 > out.points[best].metric_area_m2) best = i;
    }
    if (best < 0) break;
    searched[best] = true;
    const cv::Rect& box = out.blobs[0].blobs[out.points[best].left].box;
    // The face's skin blob is about the face's width; search a region around it with margin
    // for hair and for a blob that covers only part of the face.
    const int size = std::max(box.width, box.height);
    const cv::Rect region(box.x + box.width / 2 - size, box.y + box.height / 2 - size, 2 * size,
                          2 * size);
    face_->process_region(grey, region, box.width, out.faces);
  }
}

void Blobs3DPrepare::label(const Eigen::Isometry3d& T_W_C, Blobs3DMeasurement& out) const {
  out.head = -1;
  out.hands = {-1, -1};
  out.head_from_face = false;
  for (int f = 0; f < out.faces.count && out.head < 0; ++f) {
    const cv::Rect& box = out.faces.boxes[f];
    // A face box covers eyes to mouth; the skin blob's centroid may sit a little outside.
    const float mx = 0.2f * box.width, my = 0.2f * box.height;
    float best_area = 0.0f;
    for (int i = 0; i < out.point_count; ++i) {
      const Blob3D& p = out.points[i];
      const Eigen::Vector2f& c = out.blobs[0].blobs[p.left].centroid;
      if (!plausible(p) || c.x() < box.x - mx || c.x() > box.x + box.width + mx ||
          c.y() < box.y - my || c.y() > box.y + box.height + my) {
        continue;
      }
      if (p.metric_area_m2 > best_area) {
        best_area = p.metric_area_m2;
        out.head = i;
      }
    }
  }
  out.head_from_face = out.head >= 0;
  // Head-likeness of a blob without a face: lower is better.
  const auto head_rank = [&](const Blob3D& p) -> double {
    if (config_.head_area_m2 <= 0.0) return -static_cast<double>(p.metric_area_m2);
    return std::abs(
        std::log(std::max(static_cast<double>(p.metric_area_m2), 1e-9) / config_.head_area_m2));
  };
  if (out.head < 0) {
    for (int i = 0; i < out.point_count; ++i) {
      const Blob3D& p = out.points[i];
      if (plausible(p) && (out.head < 0 || head_rank(p) < head_rank(out.points[out.head]))) {
        out.head = i;
      }
    }
  }
  out.hand_candidate_count = 0;
  if (config_.hand_nearest_candidate) {
    for (int i = 0; i < out.point_count; ++i) {
      if (plausible(out.points[i])) out.hand_candidates[out.hand_candidate_count++] = i;
    }
  }
  out.static_hand_candidate_count = 0;
  if (config_.hand_nearest_candidate && config_.static_hands_while_locked) {
    for (int i = 0; i < out.point_count; ++i) {
      const Blob3D& p = out.points[i];
      if (plausible_area(p) && !plausible(p)) {
        out.static_hand_candidates[out.static_hand_candidate_count++] = i;
      }
    }
  }
  for (int slot = 0; slot < 2; ++slot) {
    float best_area = 0.0f;
    for (int i = 0; i < out.point_count; ++i) {
      const Blob3D& p = out.points[i];
      if (i == out.head || i == out.hands[0] || !plausible(p)) continue;
      if (p.metric_area_m2 > best_area) {
        best_area = p.metric_area_m2;
        out.hands[slot] = i;
      }
    }
  }
  // Pushed along the viewing ray in C, then mapped to W like the blob itself.
  const auto head_position_W = [&](const Blob3D& h) -> Eigen::Vector3d {
    const double range = h.p_C.norm();
    return T_W_C * (h.p_C * ((range + config_.head_offset_m) / std::max(range, 1e-9)));
  };
  out.head_candidate_count = 0;
  out.head_scored_candidates = 0;
  if (out.head < 0) return;
  out.head_W = head_position_W(out.points[out.head]);
  out.head_candidate_points[out.head_candidate_count] = out.head;
  out.head_candidates_W[out.head_candidate_count++] = out.head_W;
  out.head_scored_candidates = 1;
  if (out.head_from_face) return;
  // The other plausible blobs, most head-like first (a selection sort over <= 16 points).
  std::array<bool, Blobs3DMeasurement::kMaxPoints> taken{};
  taken[out.head] = true;
  for (;;) {
    int best = -1;
    for (int i = 0; i < out.point_count; ++i) {
      if (taken[i] || !plausible(out.points[i])) continue;
      if (best < 0 || head_rank(out.points[i]) < head_rank(out.points[best])) best = i;
    }
    if (best < 0) break;
    taken[best] = true;
    out.head_candidate_points[out.head_candidate_count] = best;
    out.head_candidates_W[out.head_candidate_count++] = head_position_W(out.points[best]);
  }
  if (config_.head_nearest_candidate) out.head_scored_candidates = out.head_candidate_count;
}

// How far below the model head centre a static blob must be to count as a resting hand, m.
constexpr double kStaticHandBelowHeadM = 0.25;

std::optional<float> blobs3d_score(const model::ModelView& view, const Blobs3DMeasurement& m,
                                   bool explain_blobs, bool exclusive_hands, bool static_hands) {
  if (!m.available(view.mask)) return std::nullopt;
  const float t = m.truncate_m;
  const auto dist = [t](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::min(t, static_cast<float>((a - b).norm()));
  };
  // A model hand against a blob: the nearer of its hand points.
  const auto hand_dist = [&](const Eigen::Vector3d& hand, const Blob3D& blob) {
    float d = dist(hand, blob.hand_point(0));
    for (int e = 1; e < blob.hand_point_count(); ++e)
      d = std::min(d, dist(hand, blob.hand_point(e)));
    return d;
  };
  float sum = 0.0f;
  int terms = 0;
  int head_point = -1;  // the blob the model head took
  // Parts the model shows no skin of (left camera) cost a constant and take no blob.
  const model::CameraView& cam = view.cameras[0];
  if (m.head >= 0 && !cam.face_visible) {
    sum += m.hidden_part_m;
    ++terms;
  } else if (m.head >= 0) {
    float head = dist(view.head_W, m.head_W);
    head_point = m.head;
    // A face joined by a raised hand: the face is the blob's end nearer the model head.
    const auto near_end = [&](int k, float d) {
      const Blob3D& blob = m.points[k];
      if (!m.holds_hand(blob)) return d;
      return std::min(d, dist(view.head_W, blob.ends_W[blob.nearer_end(view.head_W)]));
    };
    head = near_end(m.head, head);
    for (int i = 1; i < m.head_scored_candidates; ++i) {
      const float d =
          near_end(m.head_candidate_points[i], dist(view.head_W, m.head_candidates_W[i]));
      if (d < head) {
        head = d;
        head_point = m.head_candidate_points[i];
      }
    }
    // A blob the truncation away is not the head's: when the face makes no 3D blob, the
    // hand that is then the only head candidate stays free for a model hand.
    if (head >= t) head_point = -1;
    sum += head;
    ++terms;
  }
  const int static_count = static_hands ? m.static_hand_candidate_count : 0;
  if (view.mask == model::PartMask::kFullBody && m.hand_candidate_count + static_count > 0) {
    // Nearest candidate per model hand; the head's blob is left out so that model hands
    // cannot rest on the face.
    // One pass over the candidates: each model hand's nearest, and (explain_blobs) each blob's
    // distance to the nearer visible model hand, added after the hands' terms.
    // Each model hand's nearest and second-nearest hand point (2 * blob + end), so that with
    // exclusive_hands two visible model hands do not both rest on one hand point.
    struct Nearest {
      float d1, d2;
      int id1 = -1;
    };
    Nearest l{t, t}, r{t, t};
    const auto offer = [](Nearest& n, float d, int id) {
      if (d < n.d1) {
        n.d2 = n.d1;
        n.d1 = d;
        n.id1 = id;
      } else if (d < n.d2) {
        n.d2 = d;
      }
    };
    // A palm behind the scene shows no skin either, but the scene explains why.
    const bool shows_l = cam.hand_l_visible && !cam.hand_l_occluded;
    const bool shows_r = cam.hand_r_visible && !cam.hand_r_occluded;
    bool any = false;
    std::array<float, Blobs3DMeasurement::kMaxPoints> unexplained;
    int unexplained_count = 0;
    for (int i = 0; i < m.hand_candidate_count + static_count; ++i) {
      const bool moving = i < m.hand_candidate_count;
      const int k =
          moving ? m.hand_candidates[i] : m.static_hand_candidates[i - m.hand_candidate_count];
      if (k == head_point) {
        // A face joined by a raised hand: the hand may be at the end away from the model head,
        // never at the face's end, and the blob needs no other explaining.
        const Blob3D& blob = m.points[k];
        if (m.holds_hand(blob)) {
          const int far = 1 - blob.nearer_end(view.head_W);
          offer(l, dist(view.hand_l_W, blob.ends_W[far]), 2 * k + far);
          offer(r, dist(view.hand_r_W, blob.ends_W[far]), 2 * k + far);
          any = true;
        }
        continue;
      }
      // Resting hands hang below the face (W's y is down); a still face, hair or a poster
      // behind the head is a static blob too.
      if (!moving && m.points[k].p_W.y() < view.head_W.y() + kStaticHandBelowHeadM) continue;
      any = true;
      const Blob3D& blob = m.points[k];
      float to_l = t, to_r = t;
      for (int e = 0; e < blob.hand_point_count(); ++e) {
        const float dl = dist(view.hand_l_W, blob.hand_point(e));
        const float dr = dist(view.hand_r_W, blob.hand_point(e));
        offer(l, dl, 2 * k + e);
        offer(r, dr, 2 * k + e);
        to_l = std::min(to_l, dl);
        to_r = std::min(to_r, dr);
      }
      // A raised hand that no model hand reaches must cost something even when both model
      // hands rest on other skin; a hidden model hand explains nothing.
      if (moving)
        unexplained[unexplained_count++] = std::min(shows_l ? to_l : t, shows_r ? to_r : t);
    }
    if (any) {
      if (shows_l && shows_r && exclusive_hands && l.id1 >= 0 && l.id1 == r.id1) {
        // One hand keeps the shared point, the other takes its next: whichever costs less.
        sum += std::min(l.d1 + r.d2, l.d2 + r.d1);
      } else {
        sum += (shows_l ? l.d1 : m.hidden_part_m) + (shows_r ? r.d1 : m.hidden_part_m);
      }
      terms += 2;
    }
    if (explain_blobs) {
      for (int i = 0; i < unexplained_count; ++i) sum += unexplained[i];
      terms += unexplained_count;
    }
  } else if (view.mask == model::PartMask::kFullBody) {
    const int hands = m.hand_count();
    if (hands == 2) {
      const Blob3D& a = m.points[m.hands[0]];
      const Blob3D& b = m.points[m.hands[1]];
      const float straight = hand_dist(view.hand_l_W, a) + hand_dist(view.hand_r_W, b);
      const float crossed = hand_dist(view.hand_l_W, b) + hand_dist(view.hand_r_W, a);
      sum += std::min(straight, crossed);
      terms += 2;
    } else if (hands == 1) {
      const Blob3D& a = m.points[m.hands[0] >= 0 ? m.hands[0] : m.hands[1]];
      sum += std::min(hand_dist(view.hand_l_W, a), hand_dist(view.hand_r_W, a));
      terms += 1;
    }
  }
  if (terms == 0) return std::nullopt;
  return sum / static_cast<float>(terms);
}

}  // namespace hmc::cues
