#include "cues/person/person_detector.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "core/rounding.h"
#include "cues/blobs3d/blobs3d_cue.h"

namespace hmc::cues {

namespace {

int32_t find_root(std::vector<int32_t>& parent, int32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];  // path halving keeps the trees flat
    i = parent[i];
  }
  return i;
}

void unite(std::vector<int32_t>& parent, int32_t a, int32_t b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  // The smaller index becomes the root: deterministic, and roots come first in raster order.
  if (a < b) {
    parent[b] = a;
  } else if (b < a) {
    parent[a] = b;
  }
}

// 1 inside [lo_full, hi_full], falling linearly to 0 at lo_zero and hi_zero.
double trapezoid(double x, double lo_zero, double lo_full, double hi_full, double hi_zero) {
  if (x <= lo_zero || x >= hi_zero) return 0.0;
  if (x < lo_full) return (x - lo_zero) / (lo_full - lo_zero);
  if (x > hi_full) return (hi_zero - x) / (hi_zero - hi_full);
  return 1.0;
}

// The value at fraction q of a histogram of `counts` (index = value), of `total` entries.
int histogram_quantile(const int* counts, int n, int total, double q) {
  const int target = std::clamp(static_cast<int>(q * total), 0, total - 1);
  int seen = 0;
  for (int i = 0; i < n; ++i) {
    seen += counts[i];
    if (seen > target) return i;
  }
  return n - 1;
}

}  // namespace

PlaneC floor_in_camera(const model::FloorPlane& floor_W, const Eigen::Isometry3d& T_W_C) {
  const Eigen::Isometry3d T_C_W = T_W_C.inverse();
  PlaneC p;
  p.normal_C = (T_C_W.linear() * floor_W.up_W).normalized();
  p.point_C = T_C_W * floor_W.point_W;
  return p;
}

PersonInput person_input(const Blobs3DMeasurement& m, double fx, double fy, double cx, double cy,
                         const std::optional<model::FloorPlane>& floor_W,
                         const Eigen::Isometry3d& T_W_C) {
  PersonInput in;
  in.disparity = m.disparity;
  in.fx = fx;
  in.fy = fy;
  in.cx = cx;
  in.cy = cy;
  in.fx_baseline = m.fx_baseline;
  if (floor_W) in.floor_C = floor_in_camera(*floor_W, T_W_C);
  in.faces = std::span<const cv::Rect>(m.faces.boxes.data(), static_cast<size_t>(m.faces.count));
  return in;
}

void PersonDetectorConfig::validate() const {
  if (min_distance_m >= max_distance_m) {
    throw config::ConfigError("person: min_distance_m must be below max_distance_m");
  }
  if (max_distance_m > max_depth_m) {
    throw config::ConfigError("person: max_distance_m must not exceed max_depth_m");
  }
  if (min_height_m >= max_height_m) {
    throw config::ConfigError("person: min_height_m must be below max_height_m");
  }
  if (min_width_m >= max_width_m) {
    throw config::ConfigError("person: min_width_m must be below max_width_m");
  }
  if (max_span_m < max_width_m) {
    throw config::ConfigError("person: max_span_m must not be below max_width_m");
  }
  if (shoulder_band_from_m >= shoulder_band_to_m) {
    throw config::ConfigError("person: shoulder_band_from_m must be below shoulder_band_to_m");
  }
}

PersonDetector::PersonDetector(const PersonDetectorConfig& config) : config_(config) {
  config_.validate();
  examined_.reserve(kMaxExamined);
  scratch_candidates_.reserve(kMaxExamined);
  candidate_region_.reserve(kMaxExamined);
}

void PersonDetector::process(const PersonInput& in, PersonMeasurement& out) {
  if (in.disparity.empty() || in.disparity.type() != CV_16SC1) {
    throw std::invalid_argument(
        "person detector: the disparity map must be a non-empty CV_16S map in 1/16 px "
        "(cv::StereoBM's output, Blobs3DMeasurement::disparity with 3d.body_depth on)");
  }
  if (!(in.fx > 0.0 && in.fy > 0.0 && in.fx_baseline > 0.0)) {
    throw std::invalid_argument(
        "person detector: fx, fy and fx_baseline must be positive (the rig's intrinsics at "
        "the disparity map's size; got fx " +
        std::to_string(in.fx) + ", fy " + std::to_string(in.fy) + ", fx_baseline " +
        std::to_string(in.fx_baseline) + ")");
  }
  out.fx = in.fx;
  out.fy = in.fy;
  out.cx = in.cx;
  out.cy = in.cy;
  out.fx_baseline = in.fx_baseline;
  const int w = in.disparity.cols, h = in.disparity.rows;
  out.depth.create(h, w, CV_32F);
  out.labels.create(h, w, CV_8U);
  const double min_d = in.fx_baseline / config_.max_depth_m;
  for (int v = 0; v < h; ++v) {
    const int16_t* d = in.disparity.ptr<int16_t>(v);
    float* z = out.depth.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const double disp = d[u] / 16.0;
      z[u] = disp > min_d ? static_cast<float>(in.fx_baseline / disp) : 0.0f;
    }
  }
  out.floor_C = in.floor_C;
  out.floor_estimated = false;
  if (!out.floor_C && config_.estimate_floor) {
    estimate_floor(out, out.floor_C);
    out.floor_estimated = out.floor_C.has_value();
  }
  measure(in, out);
}

void PersonDetector::estimate_floor(const PersonMeasurement& out, std::optional<PlaneC>& floor) {
  const int w = out.depth.cols, h = out.depth.rows;
  floor_samples_.clear();
  for (int v = h / 2; v < h; v += 4) {
    const float* z = out.depth.ptr<float>(v);
    for (int u = 0; u < w; u += 4) {
      if (z[u] <= 0.0f) continue;
      floor_samples_.emplace_back(static_cast<float>((u - out.cx) * z[u] / out.fx),
                                  static_cast<float>((v - out.cy) * z[u] / out.fy), z[u]);
    }
  }
  const int n = static_cast<int>(floor_samples_.size());
  if (n < config_.floor_min_inliers) return;
  // Seeded alike every frame: the same map gives the same floor.
  std::mt19937 rng(26);
  std::uniform_int_distribution<int> pick(0, n - 1);
  const float cos_tilt = static_cast<float>(std::cos(config_.floor_max_tilt_rad));
  const float inlier = static_cast<float>(config_.floor_inlier_m);
  int best_count = 0;
  Eigen::Vector3f best_n = Eigen::Vector3f::Zero(), best_p = Eigen::Vector3f::Zero();
  for (int it = 0; it < config_.floor_iterations; ++it) {
    const Eigen::Vector3f& a = floor_samples_[pick(rng)];
    const Eigen::Vector3f& b = floor_samples_[pick(rng)];
    const Eigen::Vector3f& c = floor_samples_[pick(rng)];
    Eigen::Vector3f nrm = (b - a).cross(c - a);
    const float len = nrm.norm();
    if (len < 1e-6f) continue;
    nrm /= len;
    if (nrm.y() > 0.0f) nrm = -nrm;  // up is -y in C
    // A floor faces up within the head's tilt, and lies below the camera.
    if (-nrm.y() < cos_tilt || nrm.dot(-a) < 0.3f) continue;
    int count = 0;
    for (const Eigen::Vector3f& p : floor_samples_) count += std::abs(nrm.dot(p - a)) < inlier;
    if (count > best_count) {
      best_count = count;
      best_n = nrm;
      best_p = a;
    }
  }
  if (best_count < config_.floor_min_inliers) return;
  // Least-squares refinement over the inliers: the smallest principal axis.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int m = 0;
  for (const Eigen::Vector3f& p : floor_samples_) {
    if (std::abs(best_n.dot(p - best_p)) < inlier) {
      mean += p.cast<double>();
      ++m;
    }
  }
  mean /= m;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3f& p : floor_samples_) {
    if (std::abs(best_n.dot(p - best_p)) < inlier) {
      const Eigen::Vector3d d = p.cast<double>() - mean;
      cov += d * d.transpose();
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d nrm = eig.eigenvectors().col(0).normalized();
  if (nrm.y() > 0.0) nrm = -nrm;
  PlaneC plane;
  plane.normal_C = nrm;
  plane.point_C = mean;
  floor = plane;
}

void PersonDetector::measure(const PersonInput& in, PersonMeasurement& out) {
  const PersonDetectorConfig& c = config_;
  const int w = out.depth.cols, h = out.depth.rows, n = w * h;
  parent_.resize(static_cast<size_t>(n));
  region_.resize(static_cast<size_t>(n));
  disparity_.resize(static_cast<size_t>(n));
  row_count_.resize(static_cast<size_t>(h));
  col_count_.resize(static_cast<size_t>(w));
  floor_u_.resize(static_cast<size_t>(w));
  depth_hist_.resize(kDepthBins);
  // At most one region per two pixels (a checkerboard): no reallocation after the first frame.
  regions_.reserve(static_cast<size_t>(n / 2 + 1));
  out.candidates.reserve(static_cast<size_t>(c.max_candidates));
  const double fb = in.fx_baseline;

  // Foreground: matched, within the depth range, and off the floor. The height of pixel
  // (u, v) at depth z is z * (a_v + b_u) - n.p0: one multiply-add per pixel.
  const bool floor = out.floor_C.has_value();
  float n_p0 = 0.0f;
  if (floor) {
    const PlaneC& f = *out.floor_C;
    for (int u = 0; u < w; ++u) {
      floor_u_[u] = static_cast<float>(f.normal_C.x() * (u - in.cx) / in.fx);
    }
    n_p0 = static_cast<float>(f.normal_C.dot(f.point_C) + c.floor_margin_m);
  }
  for (int v = 0; v < h; ++v) {
    const float* z = out.depth.ptr<float>(v);
    const float a_v = floor ? static_cast<float>(out.floor_C->normal_C.y() * (v - in.cy) / in.fy +
                                                 out.floor_C->normal_C.z())
                            : 0.0f;
    for (int u = 0; u < w; ++u) {
      const int i = v * w + u;
      const bool fg = z[u] > 0.0f && (!floor || z[u] * (a_v + floor_u_[u]) > n_p0);
      parent_[i] = fg ? i : -1;
      disparity_[i] = fg ? static_cast<float>(fb) / z[u] : 0.0f;
    }
  }
  // Depth continuity: a disparity tolerance that is a constant depth step per metre of depth
  // (a slanted torso) plus the matcher's noise.
  const float step = static_cast<float>(c.continuity_m_per_m),
              noise = static_cast<float>(c.continuity_noise_px);
  auto joinable = [&](int i, int j) {
    const float di = disparity_[i], dj = disparity_[j];
    if (dj <= 0.0f) return false;
    // tol_d = step * fb / z = step * d.
    return std::abs(di - dj) < step * std::max(di, dj) + noise;
  };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const int i = v * w + u;
      if (parent_[i] < 0) continue;
      // Left and up neighbours; across a one-pixel hole when the neighbour has no match.
      if (u >= 1) {
        if (joinable(i, i - 1)) {
          unite(parent_, i, i - 1);
        } else if (u >= 2 && disparity_[i - 1] <= 0.0f && joinable(i, i - 2)) {
          unite(parent_, i, i - 2);
        }
      }
      if (v >= 1) {
        if (joinable(i, i - w)) {
          unite(parent_, i, i - w);
        } else if (v >= 2 && disparity_[i - w] <= 0.0f && joinable(i, i - 2 * w)) {
          unite(parent_, i, i - 2 * w);
        }
      }
    }
  }
  // Region statistics; roots come first in raster order, so region indices are too.
  regions_.clear();
  const double inv_ff = 1.0 / (in.fx * in.fy);
  for (int v = 0; v < h; ++v) {
    const float* z = out.depth.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const int i = v * w + u;
      if (parent_[i] < 0) {
        region_[i] = -1;
        continue;
      }
      const int32_t root = find_root(parent_, i);
      if (root == i) {
        region_[i] = static_cast<int32_t>(regions_.size());
        Region r;
        r.u0 = r.u1 = u;
        r.v0 = r.v1 = v;
        regions_.push_back(r);
      }
      const int k = region_[root];
      region_[i] = k;
      Region& r = regions_[k];
      ++r.pixels;
      r.area_m2 += z[u] * z[u] * inv_ff;
      r.sum_z += z[u];
      r.u0 = std::min(r.u0, u);
      r.u1 = std::max(r.u1, u);
      r.v1 = v;
    }
  }
  // Cheap gates first: area, mean distance, and not wider than any person's arm span.
  examined_.clear();
  for (int k = 0; k < static_cast<int>(regions_.size()); ++k) {
    const Region& r = regions_[k];
    if (r.area_m2 < c.min_area_m2) continue;
    const double z = r.sum_z / r.pixels;
    if (z < 0.8 * c.min_distance_m || z > 1.2 * c.max_distance_m) continue;
    if ((r.u1 - r.u0 + 1) * z / in.fx > c.max_span_m) continue;
    examined_.push_back(k);
    if (static_cast<int>(examined_.size()) >= kMaxExamined) break;
  }

  scratch_candidates_.clear();
  candidate_region_.clear();
  for (const int k : examined_) {
    const Region& r = regions_[k];
    std::fill(row_count_.begin() + r.v0, row_count_.begin() + r.v1 + 1, 0);
    std::fill(col_count_.begin() + r.u0, col_count_.begin() + r.u1 + 1, 0);
    std::fill(depth_hist_.begin(), depth_hist_.end(), 0);
    int count = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int v = r.v0; v <= r.v1; ++v) {
      const float* z = out.depth.ptr<float>(v);
      const int32_t* reg = region_.data() + v * w;
      for (int u = r.u0; u <= r.u1; ++u) {
        if (reg[u] != k) continue;
        ++row_count_[v];
        ++col_count_[u];
        ++count;
        ++depth_hist_[std::min(kDepthBins - 1, static_cast<int>(z[u] / kDepthBinM))];
        sum += Eigen::Vector3d((u - in.cx) * z[u] / in.fx, (v - in.cy) * z[u] / in.fy, z[u]);
      }
    }
    // Depth percentiles from a 1 cm histogram: linear in the pixels, no sort.
    auto quantile = [&](double q) {
      return (histogram_quantile(depth_hist_.data(), kDepthBins, count, q) + 0.5) * kDepthBinM;
    };
    PersonCandidate p;
    p.distance_m = quantile(0.5);
    const double z_lo = quantile(0.05), z_hi = quantile(0.95);
    p.depth_extent_m = z_hi - z_lo;
    const double z = p.distance_m;
    if (z < c.min_distance_m || z > c.max_distance_m) continue;
    if (p.depth_extent_m > c.max_depth_extent_m) continue;
    const int* cols = col_count_.data() + r.u0;
    const int ncols = r.u1 - r.u0 + 1;
    p.width_m = (histogram_quantile(cols, ncols, count, 0.95) -
                 histogram_quantile(cols, ncols, count, 0.05) + 1) *
                z / in.fx;
    if (p.width_m < c.min_width_m || p.width_m > c.max_width_m) continue;
    // The top: the first row of a few pixels (a stray speckle is no head).
    int top = r.v0;
    while (top < r.v1 && row_count_[top] < 3) ++top;
    int bottom = r.v1;
    while (bottom > top && row_count_[bottom] < 3) --bottom;
    p.visible_m = (bottom - top + 1) * z / in.fy;
    if (p.visible_m < c.min_visible_m) continue;
    p.cut_top = top <= 1;
    double top_u = 0.0;
    int top_n = 0;
    {
      const int32_t* reg = region_.data() + top * w;
      for (int u = r.u0; u <= r.u1; ++u) {
        if (reg[u] == k) {
          top_u += u;
          ++top_n;
        }
      }
    }
    top_u /= std::max(1, top_n);
    p.top_C = Eigen::Vector3d((top_u - in.cx) * z / in.fx, (top - in.cy) * z / in.fy, z);
    if (out.floor_C) {
      p.height_m = out.floor_C->height_of(p.top_C);
    } else {
      p.height_m = p.visible_m;
    }
    if (p.height_m < c.min_height_m) continue;
    if (p.height_m > c.max_height_m) continue;  // a lower bound when cut_top: still too tall
    // Head-and-shoulders: mean row width in the head band against the shoulder band.
    auto band_mean = [&](double from_m, double to_m) {
      const int a = top + static_cast<int>(from_m * in.fy / z);
      const int b = std::min(bottom, top + std::max(1, static_cast<int>(to_m * in.fy / z)));
      int s = 0, rows = 0;
      for (int v = a; v < b; ++v, ++rows) s += row_count_[v];
      return rows > 0 ? static_cast<double>(s) / rows : 0.0;
    };
    const double head_w = band_mean(0.0, c.head_band_m);
    const double shoulder_w = band_mean(c.shoulder_band_from_m, c.shoulder_band_to_m);
    p.shoulder_head_ratio = head_w > 0.0 ? shoulder_w / head_w : 0.0;
    // A face box whose centre lies in the head band, within the region's columns there.
    const int head_rows = std::max(2, static_cast<int>((c.head_band_m + 0.1) * in.fy / z));
    for (const cv::Rect& f : in.faces) {
      const double fu = f.x + 0.5 * f.width, fv = f.y + 0.5 * f.height;
      if (fv < top - 0.1 * in.fy / z || fv > top + head_rows) continue;
      const int fu_i = static_cast<int>(fu), fv_i = std::clamp(static_cast<int>(fv), 0, h - 1);
      if (fu_i < r.u0 || fu_i > r.u1) continue;
      // Some of the face's row must be this region's, at the face's columns.
      int hits = 0;
      const int32_t* reg = region_.data() + fv_i * w;
      for (int u = std::max(r.u0, f.x); u <= std::min(r.u1, f.x + f.width - 1); ++u) {
        hits += reg[u] == k;
      }
      if (hits * 4 >= f.width) {
        p.face = true;
        break;
      }
    }
    const double s_height = p.cut_top || !out.floor_C
                                ? trapezoid(p.height_m, c.min_height_m, 0.9, 1e9, 2e9)
                                : trapezoid(p.height_m, c.min_height_m, 0.9, 1.95, c.max_height_m);
    const double s_width = trapezoid(p.width_m, c.min_width_m, 0.35, 0.9, c.max_width_m);
    const double s_depth = trapezoid(p.depth_extent_m, -1.0, 0.0, 0.5, c.max_depth_extent_m);
    const double s_size = (s_height + s_width + s_depth) / 3.0;
    const double s_profile = std::clamp((p.shoulder_head_ratio - 1.1) / 0.7, 0.0, 1.0);
    const double s_near =
        std::clamp((c.max_distance_m - z) / (c.max_distance_m - c.min_distance_m), 0.0, 1.0);
    p.score = c.size_weight * s_size + c.profile_weight * s_profile + c.near_weight * s_near +
              (p.face ? c.face_bonus : 0.0);
    p.box = cv::Rect(r.u0, top, r.u1 - r.u0 + 1, r.v1 - top + 1);
    p.pixels = count;
    p.centroid_C = sum / count;
    scratch_candidates_.push_back(p);
    candidate_region_.push_back(k);
  }
  // Rank: score, then size, then raster order (region index): deterministic.
  std::vector<int>& order = examined_;  // reused: examined_ is no longer needed
  order.resize(scratch_candidates_.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const PersonCandidate &pa = scratch_candidates_[a], &pb = scratch_candidates_[b];
    if (pa.score != pb.score) return pa.score > pb.score;
    if (pa.pixels != pb.pixels) return pa.pixels > pb.pixels;
    return a < b;
  });
  const int kept = std::min(static_cast<int>(order.size()), c.max_candidates);
  out.candidates.clear();
  // Region -> label: reuse parent_ as a per-region table (regions_.size() <= n).
  for (int k = 0; k < static_cast<int>(regions_.size()); ++k) parent_[k] = 0;
  for (int r = 0; r < kept; ++r) {
    PersonCandidate p = scratch_candidates_[order[r]];
    p.label = r + 1;
    parent_[candidate_region_[order[r]]] = r + 1;
    out.candidates.push_back(p);
  }
  for (int v = 0; v < h; ++v) {
    uint8_t* lab = out.labels.ptr<uint8_t>(v);
    const int32_t* reg = region_.data() + v * w;
    for (int u = 0; u < w; ++u) lab[u] = reg[u] >= 0 ? static_cast<uint8_t>(parent_[reg[u]]) : 0;
  }
  if (kept == 0) {
    out.best_distance.release();
    return;
  }
  // The best mask, padded by one background pixel so that the outside is one connected area.
  inverted_.create(h + 2, w + 2, CV_8U);
  inverted_.setTo(255);
  for (int v = 0; v < h; ++v) {
    const uint8_t* lab = out.labels.ptr<uint8_t>(v);
    uint8_t* inv = inverted_.ptr<uint8_t>(v + 1) + 1;
    for (int u = 0; u < w; ++u) inv[u] = lab[u] == 1 ? 0 : 255;
  }
  if (c.fill_holes) {
    // Textureless or striped clothing leaves holes inside the person (no match, or stray
    // speckles); a silhouette term should see them as the person. Holes are what the outside
    // cannot reach; of them only pixels without a match or in a speckle (a region too small
    // to be measured) are filled: the wall seen between an arm and the torso stays outside.
    cv::floodFill(inverted_, cv::Point(0, 0), cv::Scalar(128), nullptr, cv::Scalar(0),
                  cv::Scalar(0), 4);
    for (int v = 0; v < h; ++v) {
      const int32_t* reg = region_.data() + v * w;
      uint8_t* inv = inverted_.ptr<uint8_t>(v + 1) + 1;
      for (int u = 0; u < w; ++u) {
        if (inv[u] == 255 && (reg[u] < 0 || regions_[reg[u]].area_m2 < c.min_area_m2)) {
          inv[u] = 0;
        }
      }
    }
    for (int v = 0; v < h + 2; ++v) {
      uint8_t* inv = inverted_.ptr<uint8_t>(v);
      for (int u = 0; u < w + 2; ++u) inv[u] = inv[u] == 0 ? 0 : 255;
    }
  }
  cv::distanceTransform(inverted_(cv::Rect(1, 1, w, h)), out.best_distance, cv::DIST_L2,
                        cv::DIST_MASK_PRECISE, CV_32F);
}

bool on_person(const PersonMeasurement& m, int candidate, const Eigen::Vector3d& p_C,
               double tolerance_m) {
  if (candidate < 0 || candidate >= static_cast<int>(m.candidates.size())) return false;
  if (p_C.z() <= 0.1 || m.labels.empty() || m.fx <= 0.0) return false;
  const int u = round_to_int(m.fx * p_C.x() / p_C.z() + m.cx);
  const int v = round_to_int(m.fy * p_C.y() / p_C.z() + m.cy);
  const uint8_t label = static_cast<uint8_t>(m.candidates[candidate].label);
  auto consistent = [&](int x, int y) {
    return m.labels.at<uint8_t>(y, x) == label &&
           std::abs(m.depth.at<float>(y, x) - p_C.z()) < tolerance_m;
  };
  for (int y = std::max(0, v - 2); y <= std::min(m.labels.rows - 1, v + 2); ++y) {
    for (int x = std::max(0, u - 2); x <= std::min(m.labels.cols - 1, u + 2); ++x) {
      if (consistent(x, y)) return true;
    }
  }
  // In a hole of the region (textureless or horizontally striped clothing: no match, or a
  // stray one): the region at a consistent depth within 0.4 m in at least three of the four
  // image directions.
  if (u < 0 || v < 0 || u >= m.labels.cols || v >= m.labels.rows) return false;
  const int reach = static_cast<int>(0.4 * m.fx / p_C.z());
  int sides = 0;
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int d = 0; d < 4; ++d) {
    for (int s = 1; s <= reach; ++s) {
      const int x = u + s * du[d], y = v + s * dv[d];
      if (x < 0 || y < 0 || x >= m.labels.cols || y >= m.labels.rows) break;
      if (m.labels.at<uint8_t>(y, x) != label) continue;
      sides += consistent(x, y);
      break;
    }
  }
  return sides >= 3;
}

}  // namespace hmc::cues
