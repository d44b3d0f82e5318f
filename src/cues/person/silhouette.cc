#include "cues/person/silhouette.h"

#include <algorithm>
#include <cmath>

#include "core/rounding.h"

// Every x86-64 CPU has SSE2; other targets compile the portable path, which gives the same bits.
#if defined(__SSE2__) && !defined(HMC_SILHOUETTE_SCALAR)
#define HMC_SILHOUETTE_SSE2 1
#include <xmmintrin.h>
#else
#define HMC_SILHOUETTE_SSE2 0
#endif

namespace hmc::cues {

void silhouette_samples(const PersonMeasurement& person, const SilhouetteConfig& config,
                        Silhouette& out, int candidate) {
  out.person = &person;
  out.samples.clear();
  out.valid = false;
  if (candidate < 0 || candidate >= static_cast<int>(person.candidates.size()) ||
      person.best_distance.empty() || person.labels.empty() || person.fx <= 0.0) {
    return;
  }
  const PersonCandidate& region = person.candidates[static_cast<std::size_t>(candidate)];
  const cv::Rect box = region.box & cv::Rect(0, 0, person.labels.cols, person.labels.rows);
  const uint8_t label = static_cast<uint8_t>(region.label);
  // The hips: a share of the region's height above the floor, or of its box without one.
  const bool floor = person.floor_C.has_value() && region.height_m > 0.0;
  const double min_height_m = config.upper_body_from * region.height_m;
  const int max_row = box.y + static_cast<int>((1.0 - config.upper_body_from) * box.height);
  const auto upper = [&](int u, int v, float z) {
    if (!floor) return v <= max_row;
    const Eigen::Vector3d p((u - person.cx) * z / person.fx, (v - person.cy) * z / person.fy, z);
    return person.floor_C->height_of(p) >= min_height_m;
  };
  // The region with its holes filled (best_distance 0: textureless clothing matches nowhere),
  // a hole's depth the region's median.
  const float median_z = static_cast<float>(region.distance_m);
  const bool filled = candidate == 0;
  const auto depth_at = [&](int u, int v) {
    const float z = person.depth.at<float>(v, u);
    const bool on = person.labels.at<uint8_t>(v, u) == label && z > 0.0f;
    if (!filled) return on ? z : 0.0f;
    if (person.best_distance.at<float>(v, u) > 0.0f) return 0.0f;
    return on ? z : median_z;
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

// A projected capsule: axis ends and radii, px, with what the distance needs of them.
struct Capsule {
  float au, av, ra;        ///< proximal end and radius
  float du, dv, len2, dr;  ///< b - a, |b - a|^2, rb - ra
};

// For the four region pixels (pu, pv): the image distance, px, from each pixel to the nearest
// capsule's surface (0 inside one). The distance to a capsule is that to its axis segment less
// the radius interpolated at the nearest point; every lane computes exactly what the one-pixel
// loop of the portable path does, operation for operation, so both give the same bits.
void nearest_capsule_distances(const float pu4[4], const float pv4[4], const Capsule* caps,
                               int n_caps, float out[4]) {
#if HMC_SILHOUETTE_SSE2
  const __m128 pu = _mm_loadu_ps(pu4), pv = _mm_loadu_ps(pv4);
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  __m128 best = _mm_set1_ps(1e9f);
  for (int i = 0; i < n_caps; ++i) {
    const Capsule& c = caps[i];
    const __m128 au = _mm_set1_ps(c.au), av = _mm_set1_ps(c.av);
    const __m128 du = _mm_set1_ps(c.du), dv = _mm_set1_ps(c.dv);
    __m128 t = zero;
    if (c.len2 > 1e-6f) {
      const __m128 dot =
          _mm_add_ps(_mm_mul_ps(_mm_sub_ps(pu, au), du), _mm_mul_ps(_mm_sub_ps(pv, av), dv));
      t = _mm_min_ps(_mm_max_ps(_mm_div_ps(dot, _mm_set1_ps(c.len2)), zero), one);
    }
    const __m128 eu = _mm_sub_ps(_mm_add_ps(au, _mm_mul_ps(t, du)), pu);
    const __m128 ev = _mm_sub_ps(_mm_add_ps(av, _mm_mul_ps(t, dv)), pv);
    const __m128 d = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(eu, eu), _mm_mul_ps(ev, ev)));
    const __m128 r = _mm_add_ps(_mm_set1_ps(c.ra), _mm_mul_ps(t, _mm_set1_ps(c.dr)));
    best = _mm_min_ps(_mm_max_ps(_mm_sub_ps(d, r), zero), best);
  }
  _mm_storeu_ps(out, best);
#else
  for (int l = 0; l < 4; ++l) {
    const float pu = pu4[l], pv = pv4[l];
    float best = 1e9f;
    for (int i = 0; i < n_caps; ++i) {
      const Capsule& c = caps[i];
      const float t =
          c.len2 > 1e-6f
              ? std::clamp(((pu - c.au) * c.du + (pv - c.av) * c.dv) / c.len2, 0.0f, 1.0f)
              : 0.0f;
      const float eu = c.au + t * c.du - pu, ev = c.av + t * c.dv - pv;
      const float d = std::sqrt(eu * eu + ev * ev);
      best = std::min(best, std::max(0.0f, d - (c.ra + t * c.dr)));
    }
    out[l] = best;
  }
#endif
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
    c.ra = fx * static_cast<float>(a.x_a) / az;
    c.du = fx * static_cast<float>(a.b_C.x()) / bz + cx - c.au;
    c.dv = fy * static_cast<float>(a.b_C.y()) / bz + cy - c.av;
    c.len2 = c.du * c.du + c.dv * c.dv;
    c.dr = fx * static_cast<float>(a.x_b) / bz - c.ra;
    for (int k = 0; k < kSamples; ++k) {
      const float t = (k + 0.5f) / kSamples;
      const float u = c.au + t * c.du, v = c.av + t * c.dv;
      const float z = az + t * (bz - az);
      const float r = c.ra + t * c.dr;
      const int iu = round_to_int(u), iv = round_to_int(v);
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
  const size_t n_samples = s.samples.size();
  for (size_t b = 0; b < n_samples; b += 4) {
    const size_t lanes = std::min<size_t>(4, n_samples - b);
    float pu[4] = {}, pv[4] = {}, best[4];
    for (size_t l = 0; l < lanes; ++l) pu[l] = s.samples[b + l].u, pv[l] = s.samples[b + l].v;
    nearest_capsule_distances(pu, pv, caps.data(), n_caps, best);
    for (size_t l = 0; l < lanes; ++l) {
      back += std::min(trunc, best[l] * s.samples[b + l].z / fx);
    }
  }
  return static_cast<float>(0.5 * (model_to_region + back / s.samples.size()));
}

}  // namespace hmc::cues
