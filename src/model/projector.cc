#include "model/projector.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

// Every x86-64 CPU has SSE2; HMC_PROJECTOR_SCALAR selects the portable path that other targets
// compile, so that a test can check it against the same reference.
#if defined(__SSE2__) && !defined(HMC_PROJECTOR_SCALAR)
#define HMC_PROJECTOR_SSE2 1
#include <emmintrin.h>
#else
#define HMC_PROJECTOR_SSE2 0
#endif

namespace hmc::model {
namespace {

constexpr double kNearPlaneM = 0.05;
// The constructor caps the samples over both sides of all segments at kMaxContourPoints, so no
// side has more than half of them.
constexpr int kMaxSide = CameraView::kMaxContourPoints / 2;
static_assert(kMaxSide % 4 == 0, "sample loops run on to a multiple of 4");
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

/// Along a ray from an eye, h(t) = x^2 + z^2 - r(y)^2 = (A t + B) t + cq in an occluder's
/// circularised frame, with d.y = dy the ray's axial component: is h <= 0 (inside the solid)
/// somewhere on (0, t_end] within the axial slab [slab_lo, slab_hi] (relative to the eye)?
inline bool ray_enters_solid(double A, double B, double cq, double dy, bool eye_in_slab,
                             double slab_lo, double slab_hi, double t_end) {
  double t0 = 1e-9;
  double t1 = t_end;
  // Clip to the axial slab.
  if (std::abs(dy) < 1e-12) {
    if (!eye_in_slab) return false;
  } else {
    const double inv_dy = 1.0 / dy;
    const double ta = slab_lo * inv_dy, tb = slab_hi * inv_dy;
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
    if (t1 < t0) return false;
  }
  // r >= 0 holds in the slab, so h <= 0 is exactly "inside the solid". Minimum of a quadratic
  // on an interval: ends and vertex.
  const auto h = [&](double t) { return (A * t + B) * t + cq; };
  if (h(t0) <= 0.0 || h(t1) <= 0.0) return true;
  // Vertex at tv = -B / 2A inside (t0, t1) with h(tv) = cq - B^2 / 4A <= 0, without dividing.
  const double two_a = 2.0 * A;
  return A > 0.0 && -B > two_a * t0 && -B < two_a * t1 && 2.0 * two_a * cq <= B * B;
}

/// Does the segment from camera k's eye to p_C pass through the solid cone `occ` before
/// reaching p_C (less kOcclusionToleranceM)? RayTest::hides for one point.
bool point_hidden_by(const PlacedCone& occ, int k, const Eigen::Vector3d& eye_C,
                     const Eigen::Vector3d& p_C) {
  const Eigen::Vector3d& e = occ.eye_S[k];
  Eigen::Vector3d d = occ.R_S_C * (p_C - occ.t_C_S);
  d.z() *= occ.inv_depth_ratio;
  d -= e;
  const double u0 = d.x(), u1 = d.z(), u2 = occ.beta * d.y();
  const double A = u0 * u0 + u1 * u1 - u2 * u2;
  const double B = 2.0 * (e.x() * u0 + e.z() * u1 - occ.eye_radius[k] * u2);
  const double t_end = 1.0 - kOcclusionToleranceM / std::max((p_C - eye_C).norm(), 1e-9);
  if (!(t_end > 0.0)) return false;
  return ray_enters_solid(A, B, occ.eye_h[k], d.y(), e.y() >= occ.ymin && e.y() <= occ.ymax,
                          occ.ymin - e.y(), occ.ymax - e.y(), t_end);
}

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
  Eigen::Vector2f lo_margin = Eigen::Vector2f::Zero();  ///< lo - kBoxMarginPx
  Eigen::Vector2f hi_margin = Eigen::Vector2f::Zero();  ///< hi + kBoxMarginPx
  bool all = false;  ///< unbounded (the segment reaches the near plane)
  // Bitwise on 0/1 ints rather than && and ||: the outcome is hard to predict, and evaluating
  // every cheap comparison beats a mispredicted branch.
  bool overlaps(const Capsule2& o) const {
    return (int{all} | int{o.all} |
            (int{lo.x() <= o.hi.x()} & int{o.lo.x() <= hi.x()} & int{lo.y() <= o.hi.y()} &
             int{o.lo.y() <= hi.y()})) != 0;
  }
  bool contains(const Eigen::Vector2f& p) const {
    if (all) return true;
    const Eigen::Vector2f ap = p - a;
    const float t = std::clamp(ap.dot(ab) * inv_ab2, 0.0f, 1.0f);
    return (ap - t * ab).squaredNorm() <= radius2;
  }
};

/// Can any point of the image segment with bounding box [lo, hi] lie inside the capsule?
/// Compares bounding boxes with a margin far above float rounding, so it never rejects what
/// contains() accepts. Branch-free like Capsule2::overlaps.
bool segment_may_touch(const Capsule2& c, const Eigen::Vector2f& lo, const Eigen::Vector2f& hi) {
  const int apart = int{hi.x() < c.lo_margin.x()} | int{lo.x() > c.hi_margin.x()} |
                    int{hi.y() < c.lo_margin.y()} | int{lo.y() > c.hi_margin.y()};
  return (int{c.all} | (apart ^ 1)) != 0;
}

/// The samples of one contour ruling: sample i is p0 + i dp in C, so everything about it is a
/// low-degree polynomial in i. Arrays are filled up to n rounded up to a multiple of 4, the
/// lanes of the occlusion gates; the padding samples count as hidden.
struct Ruling {
  /// |p - eye|^2 = l0 + l1 i + l2 i^2, for the occlusion tolerance.
  double l0 = 0.0, l1 = 0.0, l2 = 0.0;
  alignas(16) std::array<double, kMaxSide> z;  ///< depth in C, m
  std::array<double, kMaxSide> z_clamped;      ///< depth clamped to the near plane, m
  alignas(16) std::array<float, kMaxSide> u;   ///< image x, px
  alignas(16) std::array<float, kMaxSide> v;   ///< image y, px
  /// 0 or 1; 32 bits wide to match the float lanes of the gates.
  alignas(16) std::array<int32_t, kMaxSide> hidden;
  /// Bit l of entry b / 4: sample b + l is to be tested exactly against the current occluder.
  std::array<unsigned, kMaxSide / 4> gated;
};

/// Picks the samples of one ruling that need the exact test against one occluder: not hidden
/// yet, not nearer than the occluder's z_min, and inside its capsule (Capsule2::contains to the
/// bit). Constants are set up once per ruling and occluder, samples are taken four at a time,
/// with SSE2 where available (baseline on x86-64) and the plain tests otherwise.
class Gate {
 public:
#if HMC_PROJECTOR_SSE2
  Gate(const Capsule2& cap, double z_min)
      : all_(cap.all),
        z_min2_(_mm_set1_pd(z_min)),
        ax_(_mm_set1_ps(cap.a.x())),
        ay_(_mm_set1_ps(cap.a.y())),
        bx_(_mm_set1_ps(cap.ab.x())),
        by_(_mm_set1_ps(cap.ab.y())),
        inv_ab2_(_mm_set1_ps(cap.inv_ab2)),
        radius2_(_mm_set1_ps(cap.radius2)) {}
#else
  Gate(const Capsule2& cap, double z_min) : cap_(cap), z_min_(z_min) {}
#endif

  /// Bit l set iff sample b + l passes.
  unsigned block(const Ruling& ruling, int b) const {
#if HMC_PROJECTOR_SSE2
    const __m128d z_lo = _mm_cmpge_pd(_mm_load_pd(&ruling.z[b]), z_min2_);
    const __m128d z_hi = _mm_cmpge_pd(_mm_load_pd(&ruling.z[b + 2]), z_min2_);
    __m128 ok = _mm_shuffle_ps(_mm_castpd_ps(z_lo), _mm_castpd_ps(z_hi), _MM_SHUFFLE(2, 0, 2, 0));
    const __m128i visible = _mm_cmpeq_epi32(
        _mm_load_si128(reinterpret_cast<const __m128i*>(&ruling.hidden[b])), _mm_setzero_si128());
    ok = _mm_and_ps(ok, _mm_castsi128_ps(visible));
    if (!all_) {
      const __m128 px = _mm_sub_ps(_mm_load_ps(&ruling.u[b]), ax_);
      const __m128 py = _mm_sub_ps(_mm_load_ps(&ruling.v[b]), ay_);
      __m128 t = _mm_mul_ps(_mm_add_ps(_mm_mul_ps(px, bx_), _mm_mul_ps(py, by_)), inv_ab2_);
      // Unlike std::clamp this gives +0 for -0, which leaves p - t ab, and so the distance, as
      // it is.
      t = _mm_min_ps(_mm_max_ps(t, _mm_setzero_ps()), _mm_set1_ps(1.0f));
      const __m128 mx = _mm_sub_ps(px, _mm_mul_ps(t, bx_));
      const __m128 my = _mm_sub_ps(py, _mm_mul_ps(t, by_));
      const __m128 d2 = _mm_add_ps(_mm_mul_ps(mx, mx), _mm_mul_ps(my, my));
      ok = _mm_and_ps(ok, _mm_cmple_ps(d2, radius2_));
    }
    return static_cast<unsigned>(_mm_movemask_ps(ok));
#else
    unsigned bits = 0;
    for (int l = 0; l < 4; ++l) {
      const int i = b + l;
      if (ruling.hidden[i] == 0 && !(z_min_ > ruling.z[i]) &&
          cap_.contains(Eigen::Vector2f(ruling.u[i], ruling.v[i]))) {
        bits |= 1u << l;
      }
    }
    return bits;
#endif
  }

 private:
#if HMC_PROJECTOR_SSE2
  bool all_;
  __m128d z_min2_;
  __m128 ax_, ay_, bx_, by_, inv_ab2_, radius2_;
#else
  const Capsule2& cap_;
  double z_min_;
#endif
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
    return ray_enters_solid(A, B, cq, dy0 + dy1 * i, eye_in_slab, slab_lo, slab_hi, t_end);
  }

  /// Marks hidden the samples flagged in ruling.gated that this occluder hides; true if any.
  bool hide(Ruling& ruling, int padded) const {
#if HMC_PROJECTOR_SSE2
    const Lanes lanes(*this, ruling);
    unsigned any = 0;
    for (int b = 0; b < padded; b += 4) {
      const unsigned gated = ruling.gated[b >> 2];
      if (gated == 0) continue;
      unsigned hits = 0;
      if (gated & 3u) hits = lanes.hides2(b, b + 1);
      if (gated & 12u) hits |= lanes.hides2(b + 2, b + 3) << 2;
      hits &= gated;
      for (int l = 0; l < 4; ++l) ruling.hidden[b + l] |= static_cast<int32_t>((hits >> l) & 1u);
      any |= hits;
    }
    return any != 0;
#else
    bool any = false;
    for (int b = 0; b < padded; b += 4) {
      for (unsigned gated = ruling.gated[b >> 2]; gated != 0; gated &= gated - 1) {
        const int i = b + std::countr_zero(gated);
        if (hides(ruling, i)) {
          ruling.hidden[i] = 1;
          any = true;
        }
      }
    }
    return any;
#endif
  }

#if HMC_PROJECTOR_SSE2
  /// The constants of hides() in both lanes, set up once per ruling and occluder.
  struct Lanes {
    __m128d a0, a1, a2, b0, b1, cq, dy0, dy1, slab_lo, slab_hi, l0, l1, l2;
    __m128d one, sign, tolerance, flat_dy, t0_eye, two, four;
    bool cq_positive, eye_in_slab;

    Lanes(const RayTest& r, const Ruling& ruling)
        : a0(_mm_set1_pd(r.a0)),
          a1(_mm_set1_pd(r.a1)),
          a2(_mm_set1_pd(r.a2)),
          b0(_mm_set1_pd(r.b0)),
          b1(_mm_set1_pd(r.b1)),
          cq(_mm_set1_pd(r.cq)),
          dy0(_mm_set1_pd(r.dy0)),
          dy1(_mm_set1_pd(r.dy1)),
          slab_lo(_mm_set1_pd(r.slab_lo)),
          slab_hi(_mm_set1_pd(r.slab_hi)),
          l0(_mm_set1_pd(ruling.l0)),
          l1(_mm_set1_pd(ruling.l1)),
          l2(_mm_set1_pd(ruling.l2)),
          one(_mm_set1_pd(1.0)),
          sign(_mm_set1_pd(-0.0)),
          tolerance(_mm_set1_pd(kOcclusionToleranceM)),
          flat_dy(_mm_set1_pd(1e-12)),
          t0_eye(_mm_set1_pd(1e-9)),
          two(_mm_set1_pd(2.0)),
          four(_mm_set1_pd(4.0)),
          cq_positive(r.cq > 0.0),
          eye_in_slab(r.eye_in_slab) {}

    /// hides() for samples i0 and i1 at once, as bits 0 and 1: the same operations lane by
    /// lane, with its early returns turned into masks. std::min(x, y) is _mm_min_pd(y, x) and
    /// std::max(x, y) is _mm_max_pd(y, x), even for equal or NaN arguments.
    unsigned hides2(double i0, double i1) const {
      const __m128d i = _mm_set_pd(i1, i0);
      const __m128d zero = _mm_setzero_pd();
      const __m128d A = _mm_add_pd(_mm_mul_pd(_mm_add_pd(_mm_mul_pd(a2, i), a1), i), a0);
      const __m128d B = _mm_add_pd(_mm_mul_pd(b1, i), b0);
      const __m128d neg_b = _mm_xor_pd(B, sign);
      const __m128d bb = _mm_mul_pd(B, B);
      const __m128d two_a = _mm_mul_pd(two, A);
      const __m128d a_pos = _mm_cmpgt_pd(A, zero);
      const __m128d misses = _mm_cmplt_pd(bb, _mm_mul_pd(_mm_mul_pd(four, A), cq));
      const __m128d grows = cq_positive ? _mm_cmpge_pd(B, zero) : zero;
      const __m128d falls_outside = _mm_and_pd(
          _mm_cmpge_pd(neg_b, two_a), _mm_cmpgt_pd(_mm_add_pd(_mm_add_pd(A, B), cq), zero));
      const __m128d cheap_no =
          _mm_and_pd(a_pos, _mm_or_pd(misses, _mm_or_pd(grows, falls_outside)));
      // The square root and divisions below are the slow part, often not needed at all.
      if (_mm_movemask_pd(cheap_no) == 3) return 0;
      const __m128d dist =
          _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(_mm_add_pd(_mm_mul_pd(l2, i), l1), i), l0));
      const __m128d t_end = _mm_max_pd(_mm_sub_pd(one, _mm_div_pd(tolerance, dist)), zero);
      const __m128d dy = _mm_add_pd(dy0, _mm_mul_pd(dy1, i));
      const __m128d flat = _mm_cmplt_pd(_mm_andnot_pd(sign, dy), flat_dy);
      const __m128d inv_dy = _mm_div_pd(one, dy);
      const __m128d ta = _mm_mul_pd(slab_lo, inv_dy);
      const __m128d tb = _mm_mul_pd(slab_hi, inv_dy);
      const __m128d t0_slab = _mm_max_pd(_mm_min_pd(tb, ta), t0_eye);
      const __m128d t1_slab = _mm_min_pd(_mm_max_pd(tb, ta), t_end);
      // A flat ray stays in the slab iff the eye is in it; otherwise the clipped interval must
      // not be empty.
      const __m128d in_slab = _mm_or_pd(_mm_and_pd(flat, eye_in_slab ? flat : zero),
                                        _mm_andnot_pd(flat, _mm_cmpge_pd(t1_slab, t0_slab)));
      const __m128d t0 = _mm_or_pd(_mm_and_pd(flat, t0_eye), _mm_andnot_pd(flat, t0_slab));
      const __m128d t1 = _mm_or_pd(_mm_and_pd(flat, t_end), _mm_andnot_pd(flat, t1_slab));
      const __m128d h0 = _mm_add_pd(_mm_mul_pd(_mm_add_pd(_mm_mul_pd(A, t0), B), t0), cq);
      const __m128d h1 = _mm_add_pd(_mm_mul_pd(_mm_add_pd(_mm_mul_pd(A, t1), B), t1), cq);
      const __m128d vertex =
          _mm_and_pd(_mm_and_pd(a_pos, _mm_cmpgt_pd(neg_b, _mm_mul_pd(two_a, t0))),
                     _mm_and_pd(_mm_cmplt_pd(neg_b, _mm_mul_pd(two_a, t1)),
                                _mm_cmple_pd(_mm_mul_pd(_mm_mul_pd(two, two_a), cq), bb)));
      const __m128d hit =
          _mm_or_pd(_mm_or_pd(_mm_cmple_pd(h0, zero), _mm_cmple_pd(h1, zero)), vertex);
      const __m128d ok = _mm_andnot_pd(cheap_no, _mm_and_pd(_mm_cmpgt_pd(t_end, zero), in_slab));
      return static_cast<unsigned>(_mm_movemask_pd(_mm_and_pd(ok, hit)));
    }
  };
#endif
};

}  // namespace

Projector::Projector(const BodyModel& model, const StereoRig& rig, const ProjectorConfig& config)
    : model_(model), rig_(rig), config_(config) {
  face_visible_cos_ = std::cos(config_.face_visible_max_angle_deg * M_PI / 180.0);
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

  // Other active segments nearer than each segment somewhere in depth (the same in both
  // cameras), as bit masks: the candidates for hiding it.
  std::array<uint32_t, kSegmentCount> nearer{};
  if (config_.hidden_part_removal) {
    for (int s = 0; s < kSegmentCount; ++s) {
      if (!placed[s].active) continue;
      for (int j = 0; j < kSegmentCount; ++j) {
        const bool cand = j != s && placed[j].active && !(placed[j].z_min > placed[s].z_max);
        nearer[s] |= (cand ? 1u : 0u) << j;
      }
    }
  }

  out.mask = mask;
  out.has_right = config_.project_right;
  out.head_W = pose.face_skin;
  out.hand_l_W = pose.hand_centre_l;
  out.hand_r_W = pose.hand_centre_r;
  out.shoulder_l_W = pose.joints[kShoulderL];
  out.shoulder_r_W = pose.joints[kShoulderR];
  out.elbow_l_W = pose.joints[kElbowLJoint];
  out.elbow_r_W = pose.joints[kElbowRJoint];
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
    view.face_visible = view.hand_l_visible = view.hand_r_visible = true;
    if (config_.skin_visibility && placed[kHeadSeg].active) {
      // The head frame's -z is the face's forward direction (the model faces -z in B).
      const Eigen::Vector3d forward_C = -placed[kHeadSeg].R_C_S.col(2);
      const Eigen::Vector3d to_eye = eye_C - head_C;
      view.face_visible = forward_C.dot(to_eye) >= face_visible_cos_ * to_eye.norm();
    }
    if (config_.skin_visibility && config_.hand_occlusion && mask == PartMask::kFullBody) {
      const auto hidden = [&](const Eigen::Vector3d& p_C) {
        for (const int s : {static_cast<int>(kTorsoSeg), static_cast<int>(kHeadSeg)}) {
          if (placed[s].active && point_hidden_by(placed[s], k, eye_C, p_C)) return true;
        }
        return false;
      };
      view.hand_l_visible = !hidden(hand_l_C);
      view.hand_r_visible = !hidden(hand_r_C);
    }
    if (config_.skin_visibility) {
      // A part outside the image (or behind the camera) can show no skin either.
      const cv::Size size = rig_.processing_size();
      const auto in_image = [&](const Eigen::Vector3d& p_C, const Eigen::Vector2f& uv) {
        return p_C.z() > kNearPlaneM && uv.x() >= 0.0f && uv.y() >= 0.0f &&
               uv.x() < static_cast<float>(size.width) && uv.y() < static_cast<float>(size.height);
      };
      view.face_visible = view.face_visible && in_image(head_C, view.head);
      view.hand_l_visible = view.hand_l_visible && in_image(hand_l_C, view.hand_l);
      view.hand_r_visible = view.hand_r_visible && in_image(hand_r_C, view.hand_r);
    }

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
        capsule.lo_margin = capsule.lo.array() - kBoxMarginPx;
        capsule.hi_margin = capsule.hi.array() + kBoxMarginPx;
        capsule.all = false;
      }
    }
    // Segments whose capsules overlap in this camera, as bit masks; the relation is symmetric.
    std::array<uint32_t, kSegmentCount> overlapping{};
    if (config_.hidden_part_removal) {
      for (int s = 0; s < kSegmentCount; ++s) {
        for (int j = s + 1; j < kSegmentCount; ++j) {
          const uint32_t o = capsules[j].overlaps(capsules[s]) ? 1u : 0u;
          overlapping[s] |= o << j;
          overlapping[j] |= o << s;
        }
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
      for (uint32_t bits = nearer[s] & overlapping[s]; bits != 0; bits &= bits - 1) {
        occluders[occluder_count++] = std::countr_zero(bits);
      }
      const int n = samples_[s];
      const int padded = (n + 3) & ~3;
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
        // Plain loops over scalars, so that the compiler vectorises them (a clamp feeding a
        // division in one loop defeats its if-conversion). They run on to a multiple of 4 so
        // that no scalar remainder is left; samples past n are never read.
        const double p0x = p0.x(), p0y = p0.y(), p0z = p0.z();
        const double dpx = dp.x(), dpy = dp.y(), dpz = dp.z(), eye_x = eye_C.x();
        for (int i = 0; i < padded; ++i) {
          const double z = p0z + static_cast<double>(i) * dpz;
          ruling.z[i] = z;
          ruling.z_clamped[i] = z < kNearPlaneM ? kNearPlaneM : z;
        }
        for (int i = 0; i < padded; ++i) {
          const double di = i;
          const double x = p0x + di * dpx, y = p0y + di * dpy;
          const double inv_z = 1.0 / ruling.z_clamped[i];
          ruling.u[i] = static_cast<float>(fx * (x - eye_x) * inv_z + cx);
          ruling.v[i] = static_cast<float>(fy * y * inv_z + cy);
          // Padding lanes count as hidden, so the occlusion gates never pick them.
          ruling.hidden[i] = i >= n ? 1 : 0;
        }
        // Depth is affine in i, so only a ruling whose end reaches the near plane has samples
        // behind it; they are not emitted either way.
        bool any_hidden = false;
        if (std::min(ruling.z[0], ruling.z[n - 1]) <= kNearPlaneM) {
          for (int i = 0; i < n; ++i) ruling.hidden[i] = ruling.z[i] <= kNearPlaneM;
          any_hidden = true;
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
          const Eigen::Vector2f box_lo = px_first.cwiseMin(px_last);
          const Eigen::Vector2f box_hi = px_first.cwiseMax(px_last);
          for (int o = 0; o < occluder_count; ++o) {
            const PlacedCone& oc = placed[occluders[o]];
            const Capsule2& capsule = capsules[occluders[o]];
            const bool touches = segment_may_touch(capsule, box_lo, box_hi);
            if ((int{oc.z_min > z_far} | (int{in_front} & int{!touches})) != 0) continue;
            // Occluder by occluder over the samples keeps its constants in registers; a sample
            // is hidden iff some occluder hides it, so the order is free. The ray polynomials
            // are only set up once a sample passes the cheap gates.
            const Gate gate(capsule, oc.z_min);
            unsigned any_gated = 0;
            for (int b = 0; b < padded; b += 4) {
              const unsigned gated = gate.block(ruling, b);
              ruling.gated[b >> 2] = gated;
              any_gated |= gated;
            }
            if (any_gated == 0) continue;
            RayTest ray;
            ray.set(oc, k, p0, dp);
            any_hidden |= ray.hide(ruling, padded);
          }
        }
        if (!any_hidden && count + n <= CameraView::kMaxContourPoints) {
          // All visible: a plain copy, without a branch per sample.
          for (int i = 0; i < n; ++i) {
            view.contour[count + i] = Eigen::Vector2f(ruling.u[i], ruling.v[i]);
            view.contour_segment[count + i] = static_cast<uint8_t>(s);
          }
          count += n;
        } else {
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
    }
    view.contour_count = count;
    view.contour_total = total;
  }
}

}  // namespace hmc::model
