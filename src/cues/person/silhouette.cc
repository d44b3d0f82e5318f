#include "cues/person/silhouette.h"

#include <algorithm>
#include <cmath>

namespace hmc::cues {

void silhouette_samples(const PersonMeasurement& person, const SilhouetteConfig& config,
                        Silhouette& out) {
  out.person = &person;
  out.samples.clear();
  out.valid = false;
  if (person.candidates.empty() || person.best_distance.empty() || person.labels.empty() ||
      person.fx <= 0.0) {
    return;
  }
  const PersonCandidate& best = person.candidates.front();
  const cv::Rect box = best.box & cv::Rect(0, 0, person.labels.cols, person.labels.rows);
  const uint8_t label = static_cast<uint8_t>(best.label);
  // The hips: a share of the region's height above the floor, or of its box without one.
  const bool floor = person.floor_C.has_value() && best.height_m > 0.0;
  const double min_height_m = config.upper_body_from * best.height_m;
  const int max_row = box.y + static_cast<int>((1.0 - config.upper_body_from) * box.height);
  const auto upper = [&](int u, int v, float z) {
    if (!floor) return v <= max_row;
    const Eigen::Vector3d p((u - person.cx) * z / person.fx, (v - person.cy) * z / person.fy, z);
    return person.floor_C->height_of(p) >= min_height_m;
  };
  // The region with its holes filled (best_distance 0: textureless clothing matches nowhere),
  // a hole's depth the region's median.
  const float median_z = static_cast<float>(best.distance_m);
  const auto depth_at = [&](int u, int v) {
    if (person.best_distance.at<float>(v, u) > 0.0f) return 0.0f;
    const float z = person.depth.at<float>(v, u);
    return person.labels.at<uint8_t>(v, u) == label && z > 0.0f ? z : median_z;
  };
  int count = 0;
  for (int v = box.y; v < box.y + box.height; ++v) {
    for (int u = box.x; u < box.x + box.width; ++u) {
      const float z = depth_at(u, v);
      count += z > 0.0f && upper(u, v, z);
    }
  }
  if (count == 0) return;
  // A grid step that leaves at most max_samples of them.
  const int step =
      std::max(1, static_cast<int>(std::ceil(std::sqrt(count / double(config.max_samples)))));
  for (int v = box.y + step / 2; v < box.y + box.height; v += step) {
    for (int u = box.x + step / 2; u < box.x + box.width; u += step) {
      const float z = depth_at(u, v);
      if (z <= 0.0f || !upper(u, v, z)) continue;
      if (static_cast<int>(out.samples.size()) >= config.max_samples) break;
      out.samples.push_back({static_cast<float>(u), static_cast<float>(v), z});
    }
  }
  out.valid = true;
}

namespace {

// Distance from p to the segment a-b, and the segment parameter of the nearest point.
float point_segment(float pu, float pv, float au, float av, float bu, float bv, float& t) {
  const float du = bu - au, dv = bv - av;
  const float len2 = du * du + dv * dv;
  t = len2 > 1e-6f ? std::clamp(((pu - au) * du + (pv - av) * dv) / len2, 0.0f, 1.0f) : 0.0f;
  const float eu = au + t * du - pu, ev = av + t * dv - pv;
  return std::sqrt(eu * eu + ev * ev);
}

}  // namespace

std::optional<float> silhouette_score(const SegmentAxes& axes, const Silhouette& s, bool both_ways,
                                      double truncate_m) {
  if (!s.valid) return std::nullopt;
  const PersonMeasurement& m = *s.person;
  const float fx = static_cast<float>(m.fx), fy = static_cast<float>(m.fy);
  const float cx = static_cast<float>(m.cx), cy = static_cast<float>(m.cy);
  const float trunc = static_cast<float>(truncate_m);
  const cv::Mat& dt = m.best_distance;
  // The projected capsules: axis ends, px, and radii, px.
  struct Capsule {
    float au, av, bu, bv, ra, rb;
  };
  std::array<Capsule, model::kSegmentCount> caps{};
  int n_caps = 0;
  constexpr int kSamples = 5;
  double sum = 0.0;
  int n = 0;
  for (const SegmentAxis& a : axes) {
    if (!a.active || a.a_C.z() < 0.1 || a.b_C.z() < 0.1) continue;
    const float az = static_cast<float>(a.a_C.z()), bz = static_cast<float>(a.b_C.z());
    Capsule& c = caps[n_caps++];
    c.au = fx * static_cast<float>(a.a_C.x()) / az + cx;
    c.av = fy * static_cast<float>(a.a_C.y()) / az + cy;
    c.bu = fx * static_cast<float>(a.b_C.x()) / bz + cx;
    c.bv = fy * static_cast<float>(a.b_C.y()) / bz + cy;
    c.ra = fx * static_cast<float>(a.x_a) / az;
    c.rb = fx * static_cast<float>(a.x_b) / bz;
    for (int k = 0; k < kSamples; ++k) {
      const float t = (k + 0.5f) / kSamples;
      const float u = c.au + t * (c.bu - c.au), v = c.av + t * (c.bv - c.av);
      const float z = az + t * (bz - az);
      const float r = c.ra + t * (c.rb - c.ra);
      const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
      float d = trunc;  // off the image: not on the person the camera sees
      if (iu >= 0 && iv >= 0 && iu < dt.cols && iv < dt.rows) {
        d = std::min(trunc, std::max(0.0f, dt.at<float>(iv, iu) - r) * z / fx);
      }
      sum += d;
      ++n;
    }
  }
  if (n == 0) return std::nullopt;
  const double model_to_region = sum / n;
  if (!both_ways || s.samples.empty()) return static_cast<float>(model_to_region);
  double back = 0.0;
  for (const SilhouetteSample& q : s.samples) {
    float best = 1e9f;
    for (int i = 0; i < n_caps; ++i) {
      const Capsule& c = caps[i];
      float t = 0.0f;
      const float d = point_segment(q.u, q.v, c.au, c.av, c.bu, c.bv, t);
      best = std::min(best, std::max(0.0f, d - (c.ra + t * (c.rb - c.ra))));
    }
    back += std::min(trunc, best * q.z / fx);
  }
  return static_cast<float>(0.5 * (model_to_region + back / s.samples.size()));
}

}  // namespace hmc::cues
