#include "sim/render/renderer.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace hmc::sim {
namespace {

constexpr float kNear = 0.05f;  // m; nothing closer to a camera is drawn
constexpr float kFar = std::numeric_limits<float>::infinity();

struct V3 {
  float x = 0, y = 0, z = 0;
};
inline V3 v3(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}
inline float dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator*(float s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline float fract(float x) { return x - std::floor(x); }

cv::Vec3f colour(const std::array<double, 3>& bgr) {
  return cv::Vec3f(static_cast<float>(bgr[0]), static_cast<float>(bgr[1]),
                   static_cast<float>(bgr[2]));
}

// Pixel rectangle [x0, x1) x [y0, y1) on a canvas.
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  void unite(const Box& b) {
    if (b.empty()) return;
    if (empty()) {
      *this = b;
      return;
    }
    x0 = std::min(x0, b.x0);
    y0 = std::min(y0, b.y0);
    x1 = std::max(x1, b.x1);
    y1 = std::max(y1, b.y1);
  }
};

// Conservative screen bounds of a sphere (camera frame); the whole canvas when it reaches
// behind the near plane, empty when entirely behind.
Box sphere_box(const Eigen::Vector3d& c, double r, const PinholeCanvas& cv_) {
  const Box full{0, 0, cv_.size.width, cv_.size.height};
  if (!c.allFinite() || !std::isfinite(r)) return {};
  if (c.z() + r < kNear) return {};
  if (c.z() - r < kNear) return full;
  const double zn = c.z() - r, zf = c.z() + r;
  const double u0 = cv_.cx + cv_.fx * std::min((c.x() - r) / zn, (c.x() - r) / zf);
  const double u1 = cv_.cx + cv_.fx * std::max((c.x() + r) / zn, (c.x() + r) / zf);
  const double v0 = cv_.cy + cv_.fy * std::min((c.y() - r) / zn, (c.y() - r) / zf);
  const double v1 = cv_.cy + cv_.fy * std::max((c.y() + r) / zn, (c.y() + r) / zf);
  Box b{static_cast<int>(std::floor(std::max(0.0, u0))),
        static_cast<int>(std::floor(std::max(0.0, v0))),
        static_cast<int>(std::ceil(std::min<double>(full.x1, u1 + 1))),
        static_cast<int>(std::ceil(std::min<double>(full.y1, v1 + 1)))};
  return b;
}

// A body primitive ready for ray casting in one camera's frame.
struct Prepared {
  BodyPrimitive::Kind kind;
  BodyPart part;
  Box box;
  // Ellipsoid: M = diag(1/semi) R^T maps camera directions to the unit sphere; o = -M c.
  // Box: M = R^T into the box's axes, o = -M c, half extents `half`.
  float M[9];
  V3 o;
  float c0 = 0;
  float semi_inv[3];
  float half[3];
  V3 axes[3];  // R's columns
  V3 centre;
  // Capsule.
  V3 pa, ba;
  float baba = 0, baoa = 0, oaoa = 0, r = 0, length = 0;
};

// Albedos of the subject's materials, BGR levels.
struct Palette {
  cv::Vec3f skin, hair, feature_dark, lips, shirt, shirt_accent, trousers, shoes;
  cv::Vec3f glasses, jacket, held;
};

}  // namespace

void RenderConfig::validate() const {
  if (max_exposure_samples % 2 == 0) {
    throw config::ConfigError(
        "max_exposure_samples must be odd (the middle sample is the frame "
        "time), got " +
        std::to_string(max_exposure_samples));
  }
}

struct StereoRenderer::Camera {
  std::unique_ptr<CameraEffects> effects;
  PinholeCanvas canvas;
  bool background_valid = false;
  double background_pan = 0, background_tilt = 0;
  cv::Mat bg_colour, bg_depth, bg_label;
  cv::Mat colour, depth, label;  // the frame being composed: background outside `dirty`
  Box dirty;                     // where the last frame drew the body
  cv::Mat accumulator;
  cv::Mat scratch;
  BodyGeometry body;
  std::vector<Prepared> prepared;
  V3 light;  // direction the light travels, camera frame
  Palette palette;
  std::vector<Palette> extra_palettes;  // one per extra body
};

namespace {

// Colour and label of a body surface point. `p_cam` camera frame; `q` the ellipsoid
// unit-sphere point (left, up, forward), or {axial fraction, 0, 0} on a capsule.
void body_material(const Prepared& pr, const BodyFrame& frame, const SubjectConfig& subject,
                   const V3& p_cam, const V3& q, const Palette& cam, const V3& frame_origin,
                   const V3 frame_axes[3], cv::Vec3f& albedo, SurfaceLabel& label) {
  const ShirtConfig& shirt = subject.shirt;
  auto cloth_torso = [&]() {
    const V3 d = p_cam - frame_origin;
    const float x = dot(d, frame_axes[0]), h = dot(d, frame_axes[1]), f = dot(d, frame_axes[2]);
    label = SurfaceLabel::kCloth;
    if (h < frame.belt_height_m) {
      albedo = cam.trousers;
      return;
    }
    const float period = static_cast<float>(shirt.stripe_period_m);
    const float duty = static_cast<float>(shirt.stripe_duty);
    const bool band_h = fract(h / period) < duty;
    const bool band_x = fract(x / period + 0.5f) < duty;
    switch (shirt.pattern) {
      case ClothPattern::kPlain:
        albedo = cam.shirt;
        break;
      case ClothPattern::kStripes:
        albedo = band_h ? cam.shirt_accent : cam.shirt;
        break;
      case ClothPattern::kChecks:
        albedo = band_h && band_x   ? cam.shirt_accent
                 : band_h || band_x ? 0.5f * (cam.shirt + cam.shirt_accent)
                                    : cam.shirt;
        break;
      case ClothPattern::kPrint: {
        // A round print on the chest front: concentric rings with a bar across.
        const float dh = h - static_cast<float>(frame.chest_height_m);
        const float r = std::sqrt(x * x + dh * dh);
        albedo = cam.shirt;
        if (f > 0 && r < 0.1f) {
          const bool ring = fract(r / 0.028f) < 0.5f;
          const bool bar = std::abs(dh) < 0.012f;
          albedo = ring != bar ? cam.shirt_accent : cam.shirt;
        }
        break;
      }
    }
  };
  auto cloth_sleeve = [&](float along_m) {
    label = SurfaceLabel::kCloth;
    const float period = static_cast<float>(shirt.stripe_period_m);
    const bool band =
        shirt.pattern == ClothPattern::kStripes || shirt.pattern == ClothPattern::kChecks;
    albedo = band && fract(along_m / period) < static_cast<float>(shirt.stripe_duty)
                 ? cam.shirt_accent
                 : cam.shirt;
  };
  auto skin = [&]() {
    albedo = cam.skin;
    label = SurfaceLabel::kSkin;
  };
  // An open jacket leaves the shirt showing in a front strip a third of the chest wide.
  auto jacket_torso = [&]() {
    const V3 d = p_cam - frame_origin;
    const float x = dot(d, frame_axes[0]), h = dot(d, frame_axes[1]), f = dot(d, frame_axes[2]);
    const float strip_half = static_cast<float>(frame.chest_half_width_m) / 3.0f;
    if (h >= frame.belt_height_m && !(f > 0 && std::abs(x) < strip_half)) {
      albedo = cam.jacket;
      label = SurfaceLabel::kCloth;
    } else {
      cloth_torso();
    }
  };
  auto jacket_sleeve = [&]() {  // the jacket's sleeves reach the wrist
    albedo = cam.jacket;
    label = SurfaceLabel::kCloth;
  };
  const bool long_sleeves = shirt.sleeves == SleeveLength::kLong;
  switch (pr.part) {
    case BodyPart::kPelvis:
    case BodyPart::kAbdomen:
    case BodyPart::kChest:
    case BodyPart::kClavicle:
    case BodyPart::kShoulder:
      if (subject.jacket) {
        jacket_torso();
      } else {
        cloth_torso();
      }
      break;
    case BodyPart::kUpperArm:
      if (subject.jacket) {
        jacket_sleeve();
      } else if (long_sleeves || q.x < 0.45f) {
        cloth_sleeve(q.x * pr.length);
      } else {
        skin();
      }
      break;
    case BodyPart::kForearm:
      // Long sleeves end a few centimetres short of the wrist, as a cuff does.
      if (subject.jacket) {
        jacket_sleeve();
      } else if (long_sleeves && q.x * pr.length < pr.length - 0.05f) {
        cloth_sleeve(q.x * pr.length + 0.3f);
      } else {
        skin();
      }
      break;
    case BodyPart::kHand:
    case BodyPart::kThumb:
    case BodyPart::kNeck:
    case BodyPart::kNose:
      skin();
      break;
    case BodyPart::kLongHair:
      albedo = cam.hair;
      label = SurfaceLabel::kHair;
      break;
    case BodyPart::kHead: {
      // q: left, up, forward on the unit sphere.
      const bool long_hair = subject.hair == HairStyle::kLong;
      const bool hair = subject.hair != HairStyle::kBald &&
                        (q.y > 0.5f || (q.z < -0.3f && q.y > -0.55f) ||
                         (q.z < 0.15f && q.y > 0.22f) || (long_hair && q.z < 0.05f));
      if (hair) {
        albedo = cam.hair;
        label = SurfaceLabel::kHair;
        break;
      }
      skin();
      if (q.z < 0.35f) break;
      const float ax = std::abs(q.x);
      const float eye_u = (ax - 0.36f) / 0.12f, eye_v = (q.y - 0.14f) / 0.065f;
      if (eye_u * eye_u + eye_v * eye_v < 1.0f) {
        albedo = cam.feature_dark;
        label = SurfaceLabel::kFaceFeature;
      } else if (std::abs(ax - 0.36f) < 0.17f && std::abs(q.y - 0.3f) < 0.035f) {
        albedo = cam.hair;
        label = SurfaceLabel::kFaceFeature;
      } else if (ax < 0.27f && std::abs(q.y + 0.45f) < 0.05f) {
        albedo = cam.lips;
        label = SurfaceLabel::kFaceFeature;
      }
      break;
    }
    case BodyPart::kThigh:
    case BodyPart::kShin:
      albedo = cam.trousers;
      label = SurfaceLabel::kCloth;
      break;
    case BodyPart::kFoot:
      albedo = cam.shoes;
      label = SurfaceLabel::kShoes;
      break;
    case BodyPart::kGlasses:
      albedo = cam.glasses;
      label = SurfaceLabel::kFaceFeature;
      break;
    case BodyPart::kHeldObject:
      albedo = cam.held;
      label = SurfaceLabel::kScene;  // not the person
      break;
  }
}

Prepared prepare(const BodyPrimitive& b, const PinholeCanvas& canvas) {
  Prepared p;
  p.kind = b.kind;
  p.part = b.part;
  if (b.kind == BodyPrimitive::Kind::kCapsule) {
    // Tighter than the bounding sphere: a capsule lies in the hull of its two end spheres.
    const Box box_a = sphere_box(b.a, b.semi.x(), canvas);
    const Box box_b = sphere_box(b.b, b.semi.x(), canvas);
    p.box = box_a;
    p.box.unite(box_b);
    // One end behind the camera: the segment crosses the near plane, fall back to the sphere.
    if (box_a.empty() != box_b.empty()) {
      p.box = sphere_box(b.bound_centre(), b.bound_radius(), canvas);
    }
  } else {
    p.box = sphere_box(b.bound_centre(), b.bound_radius(), canvas);
  }
  if (b.kind == BodyPrimitive::Kind::kBox) {
    const Eigen::Matrix3d M = b.R.transpose();
    for (int i = 0; i < 9; ++i) p.M[i] = static_cast<float>(M(i / 3, i % 3));
    p.o = v3(-(M * b.a));
    for (int i = 0; i < 3; ++i) {
      p.half[i] = static_cast<float>(b.semi[i]);
      p.semi_inv[i] = static_cast<float>(1.0 / b.semi[i]);
      p.axes[i] = v3(b.R.col(i));
    }
    p.centre = v3(b.a);
  } else if (b.kind == BodyPrimitive::Kind::kEllipsoid) {
    const Eigen::Matrix3d M = b.semi.cwiseInverse().asDiagonal() * b.R.transpose();
    for (int i = 0; i < 9; ++i) p.M[i] = static_cast<float>(M(i / 3, i % 3));
    const Eigen::Vector3d o = -(M * b.a);
    p.o = v3(o);
    p.c0 = static_cast<float>(o.squaredNorm() - 1.0);
    for (int i = 0; i < 3; ++i) {
      p.semi_inv[i] = static_cast<float>(1.0 / b.semi[i]);
      p.axes[i] = v3(b.R.col(i));
    }
    p.centre = v3(b.a);
  } else {
    p.pa = v3(b.a);
    p.ba = v3(b.b - b.a);
    p.baba = dot(p.ba, p.ba);
    const V3 oa = -1.0f * p.pa;
    p.baoa = dot(p.ba, oa);
    p.oaoa = dot(oa, oa);
    p.r = static_cast<float>(b.semi.x());
    p.length = std::sqrt(p.baba);
  }
  return p;
}

// Ray from the camera centre along d (d.z = 1 for ellipsoids). Returns the depth z of the hit,
// or a negative value; fills the hit point, normal and material coordinate q.
inline float intersect(const Prepared& pr, const V3& d, V3& point, V3& normal, V3& q) {
  if (pr.kind == BodyPrimitive::Kind::kEllipsoid) {
    const V3 dl{pr.M[0] * d.x + pr.M[1] * d.y + pr.M[2] * d.z,
                pr.M[3] * d.x + pr.M[4] * d.y + pr.M[5] * d.z,
                pr.M[6] * d.x + pr.M[7] * d.y + pr.M[8] * d.z};
    const float A = dot(dl, dl), B = dot(pr.o, dl);
    const float disc = B * B - A * pr.c0;
    if (disc < 0) return -1.0f;
    const float t = (-B - std::sqrt(disc)) / A;
    if (!(t >= kNear)) return -1.0f;  // also rejects NaN from a degenerate primitive
    q = pr.o + t * dl;
    point = t * d;
    // Gradient of the quadric: R diag(1/semi) q.
    normal = (q.x * pr.semi_inv[0]) * pr.axes[0] + (q.y * pr.semi_inv[1]) * pr.axes[1] +
             (q.z * pr.semi_inv[2]) * pr.axes[2];
    return point.z;
  }
  if (pr.kind == BodyPrimitive::Kind::kBox) {
    // Slabs in the box's axes; the entry face is the one whose slab is entered last.
    const float dl[3] = {pr.M[0] * d.x + pr.M[1] * d.y + pr.M[2] * d.z,
                         pr.M[3] * d.x + pr.M[4] * d.y + pr.M[5] * d.z,
                         pr.M[6] * d.x + pr.M[7] * d.y + pr.M[8] * d.z};
    const float ol[3] = {pr.o.x, pr.o.y, pr.o.z};
    float t_in = -kFar, t_out = kFar;
    int face = 0;
    for (int i = 0; i < 3; ++i) {
      const float inv = 1.0f / dl[i];
      float t0 = (-pr.half[i] - ol[i]) * inv, t1 = (pr.half[i] - ol[i]) * inv;
      if (t0 > t1) std::swap(t0, t1);
      if (t0 > t_in) {
        t_in = t0;
        face = i;
      }
      t_out = std::min(t_out, t1);
    }
    if (!(t_in <= t_out) || !(t_in >= kNear)) return -1.0f;
    point = t_in * d;
    normal = (dl[face] > 0 ? -1.0f : 1.0f) * pr.axes[face];
    q = {(ol[0] + t_in * dl[0]) * pr.semi_inv[0], (ol[1] + t_in * dl[1]) * pr.semi_inv[1],
         (ol[2] + t_in * dl[2]) * pr.semi_inv[2]};
    return point.z;
  }
  const float inv = 1.0f / std::sqrt(dot(d, d));
  const V3 rd = inv * d;
  const V3 oa = -1.0f * pr.pa;
  const float bard = dot(pr.ba, rd), rdoa = dot(rd, oa);
  const float a = pr.baba - bard * bard;
  const float b = pr.baba * rdoa - pr.baoa * bard;
  const float c = pr.baba * pr.oaoa - pr.baoa * pr.baoa - pr.r * pr.r * pr.baba;
  const float h = b * b - a * c;
  if (h < 0) return -1.0f;
  float t = -1.0f;
  float y = 0;
  if (a > 1e-9f) {
    t = (-b - std::sqrt(h)) / a;
    y = pr.baoa + t * bard;
  }
  if (!(a > 1e-9f) || y <= 0 || y >= pr.baba) {
    const V3 oc = y <= 0 ? oa : -1.0f * (pr.pa + pr.ba);
    const float b2 = dot(rd, oc), c2 = dot(oc, oc) - pr.r * pr.r;
    const float h2 = b2 * b2 - c2;
    if (h2 <= 0) return -1.0f;
    t = -b2 - std::sqrt(h2);
  }
  if (!(t >= kNear)) return -1.0f;
  point = t * rd;
  const float s = std::clamp(dot(point - pr.pa, pr.ba) / pr.baba, 0.0f, 1.0f);
  normal = point - (pr.pa + s * pr.ba);
  q = {s, 0, 0};
  return point.z;
}

// Hash of an integer lattice point to [0, 1]: the value noise's random values, a pure function
// of position so a wall looks the same in every frame, camera and run.
inline float lattice_value(int x, int y, uint32_t octave) {
  uint32_t h = static_cast<uint32_t>(x) * 0x8DA6B343u ^ static_cast<uint32_t>(y) * 0xD8163841u ^
               (octave + 1u) * 0xCB1AB31Fu;
  h ^= h >> 13;
  h *= 0x5BD1E995u;
  h ^= h >> 15;
  return static_cast<float>(h & 0xFFFFFFu) * (1.0f / 16777215.0f);
}

// Bilinear value noise with a smoothstep fade, 0..1, one lattice cell per unit.
float value_noise(float x, float y, uint32_t octave) {
  const float fx = std::floor(x), fy = std::floor(y);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  const float tx = x - fx, ty = y - fy;
  const float sx = tx * tx * (3.0f - 2.0f * tx), sy = ty * ty * (3.0f - 2.0f * ty);
  const float a = lattice_value(ix, iy, octave), b = lattice_value(ix + 1, iy, octave);
  const float c = lattice_value(ix, iy + 1, octave), d = lattice_value(ix + 1, iy + 1, octave);
  return (a + sx * (b - a)) + sy * ((c + sx * (d - c)) - (a + sx * (b - a)));
}

cv::Vec3f surface_colour(const SceneSurface& s, float x_m, float y_m, float su, float sv) {
  const SurfaceConfig& c = s.config;
  const cv::Vec3f base = colour(c.bgr), accent = colour(c.accent_bgr);
  const float period = static_cast<float>(c.period_m);
  switch (c.pattern) {
    case SurfacePattern::kPlain:
      return base;
    case SurfacePattern::kStripes:
      return fract(y_m / period) < 0.5f ? base : accent;
    case SurfacePattern::kChecks:
      return ((static_cast<int>(std::floor(x_m / period)) +
               static_cast<int>(std::floor(y_m / period))) &
              1)
                 ? accent
                 : base;
    case SurfacePattern::kWood: {
      // Grain along x: rings that wander slowly, with fine fibres.
      const float w = y_m / period + 0.12f * std::sin(x_m * 0.7f / period) +
                      0.04f * std::sin(x_m * 5.3f / period + y_m * 1.7f / period);
      const float fibre = 0.5f + 0.5f * std::sin(6.2831853f * (y_m * 9.0f / period + 0.3f * w));
      const float g = 0.5f + 0.5f * std::sin(6.2831853f * w);
      return base + (0.8f * g * g * g + 0.2f * fibre) * (accent - base);
    }
    case SurfacePattern::kBricks: {
      // Running bond: bricks period_m long, courses about a third of that (a 215 x 65 mm
      // brick with its joint), every other course shifted by half a brick.
      const float course = 0.32f * period, mortar = 0.045f * period;
      const float row = std::floor(y_m / course);
      const float along = x_m / period + 0.5f * (static_cast<int>(row) & 1);
      const float col = std::floor(along);
      if ((y_m - row * course) < mortar || (along - col) * period < mortar) return accent;
      // Each brick a little lighter or darker, as fired bricks are.
      const float shade =
          0.88f + 0.24f * lattice_value(static_cast<int>(col), static_cast<int>(row), 7u);
      return shade * base;
    }
    case SurfacePattern::kNoise: {
      // Five octaves from period_m down to period_m / 16, each 0.7 of the amplitude of the
      // last: more fine detail than natural 1/f texture, for a wall stereo can match anywhere.
      // Stretched about the middle so the wall spans most of bgr..accent_bgr.
      float sum = 0, amplitude = 1, norm = 0, frequency = 1.0f / period;
      for (uint32_t o = 0; o < 5; ++o) {
        sum += amplitude * value_noise(x_m * frequency, y_m * frequency, o);
        norm += amplitude;
        amplitude *= 0.7f;
        frequency *= 2.0f;
      }
      const float n = std::clamp(0.5f + 2.5f * (sum / norm - 0.5f), 0.0f, 1.0f);
      return base + n * (accent - base);
    }
    case SurfacePattern::kPhoto: {
      const int px = std::clamp(static_cast<int>((su + 1.0f) * 0.5f * (s.photo.cols - 1) + 0.5f), 0,
                                s.photo.cols - 1);
      const int py = std::clamp(static_cast<int>((1.0f - sv) * 0.5f * (s.photo.rows - 1) + 0.5f), 0,
                                s.photo.rows - 1);
      const cv::Vec3b t = s.photo.at<cv::Vec3b>(py, px);
      return cv::Vec3f(t[0] * base[0], t[1] * base[1], t[2] * base[2]) * (1.0f / 255.0f);
    }
  }
  return base;
}

void render_background(const Scene& scene, const Eigen::Isometry3d& T_cam_W,
                       const PinholeCanvas& canvas, cv::Mat& colour_out, cv::Mat& depth,
                       cv::Mat& label) {
  colour_out.create(canvas.size, CV_32FC3);
  depth.create(canvas.size, CV_32F);
  label.create(canvas.size, CV_8U);
  const SceneConfig& config = scene.config();
  colour_out.setTo(cv::Scalar(config.void_bgr[0], config.void_bgr[1], config.void_bgr[2]));
  depth.setTo(kFar);
  label.setTo(static_cast<int>(SurfaceLabel::kNone));
  const Eigen::Vector3d light_cam = T_cam_W.linear() * scene.light_dir_W();
  const float ambient = static_cast<float>(config.light.ambient);
  const float diffuse = static_cast<float>(config.light.diffuse);
  const float fx = static_cast<float>(canvas.fx), fy = static_cast<float>(canvas.fy);
  const float cx = static_cast<float>(canvas.cx), cy = static_cast<float>(canvas.cy);
  for (const SceneQuad& quad : scene.quads()) {
    const Eigen::Vector3d c = T_cam_W * quad.centre_W;
    const Eigen::Vector3d hu = T_cam_W.linear() * quad.half_u_W;
    const Eigen::Vector3d hv = T_cam_W.linear() * quad.half_v_W;
    Eigen::Vector3d n = hu.cross(hv).normalized();
    const double n_dot_c = n.dot(c);
    if (std::abs(n_dot_c) < 1e-9) continue;  // seen edge-on
    if (n_dot_c > 0) n = -n;                 // face the camera
    Box box{0, 0, canvas.size.width, canvas.size.height};
    if (!quad.infinite) {
      Box b;
      bool behind = false;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d corner =
            c + ((k & 1) ? 1.0 : -1.0) * hu + ((k & 2) ? 1.0 : -1.0) * hv;
        if (corner.z() < kNear) {
          behind = true;
          break;
        }
        const double u = canvas.cx + canvas.fx * corner.x() / corner.z();
        const double v = canvas.cy + canvas.fy * corner.y() / corner.z();
        b.unite(Box{static_cast<int>(std::floor(u)), static_cast<int>(std::floor(v)),
                    static_cast<int>(std::floor(u)) + 2, static_cast<int>(std::floor(v)) + 2});
      }
      if (!behind) {
        box = Box{std::max(0, b.x0), std::max(0, b.y0), std::min(canvas.size.width, b.x1),
                  std::min(canvas.size.height, b.y1)};
      }
    }
    if (box.empty()) continue;
    const SceneSurface& surface = scene.surfaces()[quad.surface];
    const float shade = ambient + diffuse * static_cast<float>(std::abs(n.dot(light_cam)));
    const SurfaceLabel surface_label =
        surface.config.skin_like ? SurfaceLabel::kSkinLikeObject : SurfaceLabel::kScene;
    const V3 nf = v3(n), cf = v3(c);
    const float plane = dot(nf, cf);
    const double lu = hu.norm(), lv = hv.norm();
    const V3 uf = v3(hu / (quad.infinite ? lu : lu * lu));
    const V3 vf = v3(hv / (quad.infinite ? lv : lv * lv));
    const float scale_u = static_cast<float>(quad.infinite ? 1.0 : lu);
    const float scale_v = static_cast<float>(quad.infinite ? 1.0 : lv);
    for (int y = box.y0; y < box.y1; ++y) {
      float* zrow = depth.ptr<float>(y);
      cv::Vec3f* crow = colour_out.ptr<cv::Vec3f>(y);
      uint8_t* lrow = label.ptr<uint8_t>(y);
      const float dy = (y - cy) / fy;
      for (int x = box.x0; x < box.x1; ++x) {
        const V3 d{(x - cx) / fx, dy, 1.0f};
        const float nd = dot(nf, d);
        if (std::abs(nd) < 1e-9f) continue;
        const float t = plane / nd;
        if (t < kNear || t >= zrow[x]) continue;
        const V3 rel = t * d - cf;
        const float su = dot(rel, uf), sv = dot(rel, vf);
        if (!quad.infinite && (std::abs(su) > 1.0f || std::abs(sv) > 1.0f)) continue;
        zrow[x] = t;
        crow[x] = shade * surface_colour(surface, su * scale_u, sv * scale_v, su, sv);
        lrow[x] = static_cast<uint8_t>(surface_label);
      }
    }
  }
}

Box render_body(const std::vector<Prepared>& prepared, const BodyGeometry& body,
                const SubjectConfig& subject, const Palette& palette, const V3& light,
                const PinholeCanvas& canvas, float ambient, float diffuse, cv::Mat& colour_out,
                cv::Mat& depth, cv::Mat* label) {
  const float fx = static_cast<float>(canvas.fx), fy = static_cast<float>(canvas.fy);
  const float cx = static_cast<float>(canvas.cx), cy = static_cast<float>(canvas.cy);
  const V3 origin = v3(body.frame.origin);
  const V3 axes[3] = {v3(body.frame.R.col(0)), v3(body.frame.R.col(1)), v3(body.frame.R.col(2))};
  Box touched;
  for (const Prepared& pr : prepared) {
    if (pr.box.empty()) continue;
    touched.unite(pr.box);
    for (int y = pr.box.y0; y < pr.box.y1; ++y) {
      float* zrow = depth.ptr<float>(y);
      cv::Vec3f* crow = colour_out.ptr<cv::Vec3f>(y);
      uint8_t* lrow = label ? label->ptr<uint8_t>(y) : nullptr;
      const float dy = (y - cy) / fy;
      for (int x = pr.box.x0; x < pr.box.x1; ++x) {
        const V3 d{(x - cx) / fx, dy, 1.0f};
        V3 point, normal, q;
        const float z = intersect(pr, d, point, normal, q);
        if (z < 0 || z >= zrow[x]) continue;
        cv::Vec3f albedo;
        SurfaceLabel surface = SurfaceLabel::kSkin;
        body_material(pr, body.frame, subject, point, q, palette, origin, axes, albedo, surface);
        const float n_len = std::sqrt(dot(normal, normal));
        const float lambert = n_len > 0 ? std::max(0.0f, -dot(normal, light) / n_len) : 0.0f;
        zrow[x] = z;
        crow[x] = (ambient + diffuse * lambert) * albedo;
        if (lrow) lrow[x] = static_cast<uint8_t>(surface);
      }
    }
  }
  return touched;
}

}  // namespace

StereoRenderer::StereoRenderer(const model::StereoCalibration& calib, const RenderConfig& config,
                               const SubjectConfig& subject, std::shared_ptr<const Scene> scene,
                               uint64_t seed, std::vector<ExtraBody> extra_bodies)
    : calib_(calib),
      config_(config),
      subject_(subject),
      extra_bodies_(std::move(extra_bodies)),
      scene_(std::move(scene)) {
  if (!scene_) throw std::invalid_argument("StereoRenderer: no scene");
  for (std::size_t i = 0; i < extra_bodies_.size(); ++i) {
    if (!extra_bodies_[i].pose_at) {
      throw std::invalid_argument("StereoRenderer: extra body " + std::to_string(i) +
                                  " has no pose_at");
    }
  }
  extra_samples_W_.resize(extra_bodies_.size());
  config_.validate();
  const Eigen::Vector3d rot(config_.right_camera_rotation_error_rad.data());
  const Eigen::Vector3d shift(config_.right_camera_translation_error_m.data());
  right_error_ = rot != Eigen::Vector3d::Zero() || shift != Eigen::Vector3d::Zero();
  if (right_error_) {
    // p_calibrated = R p_rendered + t: the rotation vector, then the shift in the calibrated
    // right camera's frame.
    if (rot.norm() > 0)
      T_right_error_.linear() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).toRotationMatrix();
    T_right_error_.translation() = shift;
  }
  rig_ = std::make_unique<model::StereoRig>(calib, cv::Size(calib.left.width, calib.left.height));
  const cv::Mat& R1 = rig_->R1();
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = R1.at<double>(r, c);
  }
  T_C_cam_.linear() = R;
  // One place for a subject's albedos, so extra bodies are coloured as the main person is.
  const auto make_palette = [](const SubjectConfig& subject) {
    Palette palette;
    palette.skin = colour(subject.skin_bgr);
    palette.hair = colour(subject.hair_bgr);
    palette.feature_dark = cv::Vec3f(35, 30, 35);
    palette.lips =
        cv::Vec3f(0.7f * palette.skin[0], 0.7f * palette.skin[1], 0.9f * palette.skin[2]);
    palette.shirt = colour(subject.shirt.base_bgr);
    palette.shirt_accent = colour(subject.shirt.accent_bgr);
    palette.trousers = colour(subject.trousers_bgr);
    palette.shoes = colour(subject.shoes_bgr);
    palette.glasses = colour(subject.glasses_bgr);
    palette.jacket = colour(subject.jacket_bgr);
    palette.held = colour(subject.held_object.bgr);
    return palette;
  };
  for (int c = 0; c < 2; ++c) {
    auto cam = std::make_unique<Camera>();
    cam->effects = std::make_unique<CameraEffects>(c == 0 ? calib.left : calib.right, c,
                                                   config_.effects, seed, config_.optics_blur_px);
    cam->canvas = cam->effects->canvas();
    cam->palette = make_palette(subject);
    for (const ExtraBody& e : extra_bodies_) cam->extra_palettes.push_back(make_palette(e.subject));
    cameras_[c] = std::move(cam);
  }
}

StereoRenderer::~StereoRenderer() = default;

Eigen::Isometry3d StereoRenderer::T_W_camera(int camera, double pan_rad, double tilt_rad) const {
  const Eigen::Isometry3d T_W_left = rig_->T_W_C(pan_rad, tilt_rad) * T_C_cam_;
  if (camera == 0) return T_W_left;
  const Eigen::Isometry3d T_W_right = T_W_left * calib_.T_left_right();
  return right_error_ ? T_W_right * T_right_error_ : T_W_right;
}

void StereoRenderer::render(uint64_t frame, double t_s, double pan_rad, double tilt_rad,
                            const PoseAt& pose_at, StereoImages& out) {
  // How far the body moves in the image during the exposure sets the number of samples.
  PointSet first, last;
  const double half = 0.5 * config_.exposure_s;
  int samples = 1;
  if (config_.exposure_s > 0 && config_.max_exposure_samples > 1) {
    const Eigen::Isometry3d T_cam_W = T_W_camera(0, pan_rad, tilt_rad).inverse();
    double motion_px = 0;
    // The fastest of all bodies sets the samples: every body is drawn at the same instants.
    for (std::size_t body = 0; body <= extra_bodies_.size(); ++body) {
      const PoseAt& body_pose = body == 0 ? pose_at : extra_bodies_[body - 1].pose_at;
      body_pose(t_s - half, first);
      body_pose(t_s + half, last);
      for (int k = 0; k < kPointCount; ++k) {
        const Eigen::Vector3d a = T_cam_W * first[k], b = T_cam_W * last[k];
        if (a.z() < kNear || b.z() < kNear) continue;
        const double du = calib_.left.K(0, 0) * (a.x() / a.z() - b.x() / b.z());
        const double dv = calib_.left.K(1, 1) * (a.y() / a.z() - b.y() / b.z());
        motion_px = std::max(motion_px, std::hypot(du, dv));
      }
    }
    samples = static_cast<int>(std::ceil(motion_px / config_.blur_step_px));
    samples = std::clamp(samples | 1, 1, config_.max_exposure_samples);
  }
  last_samples_ = samples;
  if (static_cast<int>(samples_W_.size()) < samples) samples_W_.resize(samples);
  PointSet points;
  for (int k = 0; k < samples; ++k) {
    const double t = samples == 1 ? t_s : t_s - half + config_.exposure_s * (k + 0.5) / samples;
    pose_at(t, points);
    build_body(points, subject_, config_.legs, samples_W_[k]);
    for (std::size_t e = 0; e < extra_bodies_.size(); ++e) {
      std::vector<BodyGeometry>& extra = extra_samples_W_[e];
      if (static_cast<int>(extra.size()) < samples) extra.resize(samples);
      extra_bodies_[e].pose_at(t, points);
      build_body(points, extra_bodies_[e].subject, config_.legs, extra[k]);
    }
  }
  sample_count_ = samples;
  tbb::parallel_for(0, 2, [&](int c) {
    render_camera(c, t_s, frame, pan_rad, tilt_rad, c == 0 ? out.left : out.right,
                  c == 0 ? out.left_labels : out.right_labels);
  });
}

void StereoRenderer::render_camera(int camera, double t_s, uint64_t frame, double pan_rad,
                                   double tilt_rad, cv::Mat& image, cv::Mat& labels) {
  Camera& cam = *cameras_[camera];
  const Eigen::Isometry3d T_cam_W = T_W_camera(camera, pan_rad, tilt_rad).inverse();
  if (!cam.background_valid || cam.background_pan != pan_rad || cam.background_tilt != tilt_rad) {
    render_background(*scene_, T_cam_W, cam.canvas, cam.bg_colour, cam.bg_depth, cam.bg_label);
    cam.background_valid = true;
    cam.background_pan = pan_rad;
    cam.background_tilt = tilt_rad;
    cam.bg_colour.copyTo(cam.colour);
    cam.bg_label.copyTo(cam.label);
    cam.bg_depth.copyTo(cam.depth);
  } else if (!cam.dirty.empty()) {
    // Only the last frame's body area differs from the background: restore just that.
    const cv::Rect rect(cam.dirty.x0, cam.dirty.y0, cam.dirty.x1 - cam.dirty.x0,
                        cam.dirty.y1 - cam.dirty.y0);
    cv::Mat colour_roi = cam.colour(rect), label_roi = cam.label(rect), depth_roi = cam.depth(rect);
    cam.bg_colour(rect).copyTo(colour_roi);
    cam.bg_label(rect).copyTo(label_roi);
    cam.bg_depth(rect).copyTo(depth_roi);
  }
  cam.dirty = Box{};
  cam.light = v3(T_cam_W.linear() * scene_->light_dir_W());
  const float ambient = static_cast<float>(scene_->config().light.ambient);
  const float diffuse = static_cast<float>(scene_->config().light.diffuse);
  // Union of the screen boxes of every exposure sample: the only area the body changes.
  // Body 0 is the main person, body e + 1 extra body e.
  const int bodies = 1 + static_cast<int>(extra_bodies_.size());
  auto prepare_sample = [&](int k, int body) {
    transform_body(body == 0 ? samples_W_[k] : extra_samples_W_[body - 1][k], T_cam_W, cam.body);
    cam.prepared.clear();
    for (const BodyPrimitive& b : cam.body.primitives)
      cam.prepared.push_back(prepare(b, cam.canvas));
  };
  // Draws the prepared body into the z-buffer shared by all bodies; returns its screen box.
  auto draw = [&](int body, cv::Mat* label) {
    const SubjectConfig& subject = body == 0 ? subject_ : extra_bodies_[body - 1].subject;
    const Palette& palette = body == 0 ? cam.palette : cam.extra_palettes[body - 1];
    return render_body(cam.prepared, cam.body, subject, palette, cam.light, cam.canvas, ambient,
                       diffuse, cam.colour, cam.depth, label);
  };
  const int middle = sample_count_ / 2;
  if (sample_count_ == 1) {
    for (int body = 0; body < bodies; ++body) {
      prepare_sample(0, body);
      cam.dirty.unite(draw(body, &cam.label));
    }
  } else {
    Box roi;
    for (int k = 0; k < sample_count_; ++k) {
      for (int body = 0; body < bodies; ++body) {
        prepare_sample(k, body);
        for (const Prepared& p : cam.prepared) roi.unite(p.box);
      }
    }
    if (!roi.empty()) {
      const cv::Rect rect(roi.x0, roi.y0, roi.x1 - roi.x0, roi.y1 - roi.y0);
      cam.accumulator.create(rect.size(), CV_32FC3);
      cam.accumulator.setTo(cv::Scalar::all(0));
      cam.dirty = roi;
      for (int k = 0; k < sample_count_; ++k) {
        cv::Mat colour_roi = cam.colour(rect);
        cam.bg_colour(rect).copyTo(colour_roi);
        cv::Mat depth_roi = cam.depth(rect);
        cam.bg_depth(rect).copyTo(depth_roi);
        for (int body = 0; body < bodies; ++body) {
          prepare_sample(k, body);
          draw(body, k == middle ? &cam.label : nullptr);
        }
        cam.accumulator += colour_roi;
      }
      cam.accumulator.convertTo(cam.colour(rect), CV_32FC3, 1.0 / sample_count_);
    }
  }
  cam.effects->apply(cam.colour, cam.label, t_s, frame, image, labels, cam.scratch);
}

}  // namespace hmc::sim
