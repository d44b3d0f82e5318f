#include "sim/synth/random_world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include "sim/world/motion.h"
#include "sim/world/procedural.h"

namespace hmc::sim {
namespace {

namespace fs = std::filesystem;
using Bgr = std::array<double, 3>;

constexpr std::string_view kProcedural = "procedural:";
constexpr double kPi = 3.14159265358979323846;
// A clip is rendered from the first seconds of its motion: the benchmark's 150 frames at 30 fps.
constexpr double kClipWindowS = 5.0;
// A walk whose pelvis spans more depth than this over the window starts elsewhere in its clip
// (a few draws), so that it fits the stereo range once pushed back, m.
constexpr double kMaxWalkDepthSpanM = 3.0;
// People keep this far from the robot's head (pelvis depth, m); the stereo range starts at 0.8 m.
constexpr double kNearestApproachM = 1.0;

// A splitmix64 stream: the same numbers on every platform, unlike std:: distributions.
class Draw {
 public:
  Draw(uint64_t seed, uint64_t salt) : state_(seed * 0x9E3779B97F4A7C15ull ^ (salt + 0x632BE5AB)) {
    next();
  }
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Log-uniform in [lo, hi], for multiplicative quantities.
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  double normal() {
    // Box-Muller; 1 - u keeps the log's argument in (0, 1].
    const double u = 1.0 - uniform();
    const double v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * v);
  }
  double normal(double mean, double sd) { return mean + sd * normal(); }
  /// A normal value redrawn until it is inside [lo, hi] (a truncated normal).
  double normal_in(double mean, double sd, double lo, double hi) {
    for (int i = 0; i < 64; ++i) {
      const double x = normal(mean, sd);
      if (x >= lo && x <= hi) return x;
    }
    return std::clamp(mean, lo, hi);
  }
  bool chance(double p) { return uniform() < p; }
  int index(std::size_t n) {
    return static_cast<int>(std::min<uint64_t>(n - 1, static_cast<uint64_t>(uniform() * n)));
  }
  /// An index drawn with the given weights.
  int weighted(std::initializer_list<double> weights) {
    double total = 0;
    for (double w : weights) total += w;
    double x = uniform() * total;
    int i = 0;
    for (double w : weights) {
      if (x < w) return i;
      x -= w;
      ++i;
    }
    return i - 1;
  }

 private:
  uint64_t state_;
};

// Separate streams per aspect, so a change to how rooms are drawn leaves the people as they were.
enum Stream : uint64_t { kPersonStream = 1, kRoomStream, kLightStream, kMotionStream, kByStream };

Bgr clamp_bgr(const Bgr& c) {
  return {std::clamp(c[0], 0.0, 255.0), std::clamp(c[1], 0.0, 255.0), std::clamp(c[2], 0.0, 255.0)};
}

Bgr jitter(Draw& d, const Bgr& c, double sd) {
  return clamp_bgr({d.normal(c[0], sd), d.normal(c[1], sd), d.normal(c[2], sd)});
}

// HSV (h in degrees, s and v in 0..1) to 8-bit BGR.
Bgr hsv_bgr(double h, double s, double v) {
  h = std::fmod(std::fmod(h, 360.0) + 360.0, 360.0);
  const double c = v * s;
  const double x = c * (1.0 - std::fabs(std::fmod(h / 60.0, 2.0) - 1.0));
  const double m = v - c;
  double r = 0, g = 0, b = 0;
  switch (static_cast<int>(h / 60.0)) {
    case 0:
      r = c, g = x;
      break;
    case 1:
      r = x, g = c;
      break;
    case 2:
      g = c, b = x;
      break;
    case 3:
      g = x, b = c;
      break;
    case 4:
      r = x, b = c;
      break;
    default:
      r = c, b = x;
      break;
  }
  return {255.0 * (b + m), 255.0 * (g + m), 255.0 * (r + m)};
}

double srgb_to_linear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double linear_to_srgb(double c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}
constexpr double kWhiteX = 0.95047, kWhiteY = 1.0, kWhiteZ = 1.08883;  // D65

// Skin colour by Fitzpatrick phototype, CIELAB (D65): group means in the bands of the
// individual typology angle that Chardon et al. (1991) defined and Del Bino et al. (2006, 2013)
// measured on skin of every origin (L* from about 70 on very light skin to about 30 on dark,
// b* 12..19, a* 9..12). Each type's ITA lies in its band (phototype_from_lab).
struct SkinGroup {
  double L, a, b;
};
constexpr SkinGroup kSkinGroups[6] = {
    {70.0, 9.0, 12.0},  {65.0, 10.0, 15.0}, {61.0, 11.0, 16.5},
    {55.0, 12.0, 18.0}, {45.0, 12.0, 18.0}, {33.0, 10.0, 14.0},
};

// Body proportions as fractions of stature (Winter, "Biomechanics and Motor Control of Human
// Movement", fig. 4.1, after Drillis and Contini 1966): upper arm 0.186 H, forearm 0.146 H,
// hand 0.108 H. Shoulder breadth between the joint centres: the biacromial breadth (ANSUR II,
// 2012: women 36.5 cm at 162.8 cm stature, men 41.5 cm at 175.6 cm) less the acromion's
// overhang of the humeral head, about 2.5 cm each side. Children (6-10 years) have relatively
// shorter limbs and a larger head.
struct Proportions {
  double upper_arm = 0.186, forearm = 0.146, hand = 0.108, biacromial = 0.230;
};

}  // namespace

struct RandomWorldSampler::MotionFacts {
  double duration_s = 0;
  double natural_height_m = 1.7;
  double upper_arm = 0.3, forearm = 0.25, hand = 0.18, shoulder_breadth = 0.3;
  bool walks = false;
};

namespace {

using MotionFacts = RandomWorldSampler::MotionFacts;

std::string motion_source(const std::string& motion, const WorldPool& pool) {
  if (motion.rfind(kProcedural, 0) == 0) return motion;
  return fs::absolute(pool.motions_dir / motion).lexically_normal().string();
}

// The file's own skeleton, measured once at its first frame, unscaled.
MotionFacts measure_motion(const std::string& motion, const WorldPool& pool) {
  const Motion m = open_world_motion(motion_source(motion, pool), pool.skeletons_dir,
                                     PlacementConfig{}, "", 20.0);
  MotionFrame f;
  m.sample(0.0, f);
  const auto& p = f.points;
  MotionFacts facts;
  facts.duration_s = m.duration_s();
  facts.natural_height_m = m.natural_height_m();
  facts.upper_arm =
      0.5 * ((p[kPShoulderL] - p[kPElbowL]).norm() + (p[kPShoulderR] - p[kPElbowR]).norm());
  facts.forearm = 0.5 * ((p[kPElbowL] - p[kPWristL]).norm() + (p[kPElbowR] - p[kPWristR]).norm());
  facts.hand = 0.5 * ((p[kPWristL] - p[kPHandTipL]).norm() + (p[kPWristR] - p[kPHandTipR]).norm());
  facts.shoulder_breadth = (p[kPShoulderL] - p[kPShoulderR]).norm();
  // Over its whole clip, does the pelvis travel (a walk) rather than stay put?
  MotionFrame g;
  m.sample(m.duration_s(), g);
  facts.walks = (g.points[kPTorso] - p[kPTorso]).norm() > 0.8 ||
                motion.find("walk") != std::string::npos || motion == "procedural:crossing" ||
                motion == "procedural:steps";
  return facts;
}

// The pelvis's nearest and farthest depth (W's z, m) over the first `window_s` of the motion
// as placed: a walk placed by its mean pelvis can pass through the camera or the wall.
std::pair<double, double> pelvis_depth_range(const std::string& source, const WorldPool& pool,
                                             const PlacementConfig& placement, double window_s) {
  const Motion m = open_world_motion(source, pool.skeletons_dir, placement, "", 20.0);
  MotionFrame f;
  double near = std::numeric_limits<double>::infinity();
  double far = -near;
  for (double t = 0.0; t <= window_s + 1e-9; t += 1.0 / 30.0) {  // every frame at 30 fps
    m.sample(t, f);
    near = std::min(near, f.points[kPTorso].z());
    far = std::max(far, f.points[kPTorso].z());
  }
  return {near, far};
}

struct Person {
  SubjectConfig subject;
  SegmentScales segments;
  int skin_type = 0;
  bool child = false;
};

Bgr skin_colour(Draw& d, int type) {
  const SkinGroup& g = kSkinGroups[type - 1];
  std::array<double, 3> lab{};
  for (int i = 0; i < 32; ++i) {
    lab = {d.normal(g.L, 3.0), d.normal(g.a, 2.0), d.normal(g.b, 2.0)};
    if (phototype_from_lab(lab) == type) break;
    lab = {g.L, g.a, g.b};
  }
  return lab_to_bgr(lab);
}

// A cloth colour from the whole range: black, white, greys, skin-like beige and brown, and
// hues of any saturation.
Bgr cloth_colour(Draw& d) {
  switch (d.weighted({0.14, 0.12, 0.1, 0.14, 0.1, 0.4})) {
    case 0:
      return jitter(d, {25, 25, 28}, 6);
    case 1:
      return jitter(d, {232, 235, 235}, 8);
    case 2: {
      const double v = d.uniform(70, 190);
      return jitter(d, {v, v, v}, 5);
    }
    case 3:
      return skin_colour(d, 1 + d.index(4));  // beige, tan: skin-like on purpose
    case 4:
      return hsv_bgr(d.uniform(18, 35), d.uniform(0.4, 0.8), d.uniform(0.2, 0.5));
    default:
      return hsv_bgr(d.uniform(0, 360), d.uniform(0.25, 1.0), d.uniform(0.25, 0.95));
  }
}

Person draw_person(Draw& d, const MotionFacts& facts) {
  Person person;
  SubjectConfig& s = person.subject;
  const bool woman = d.chance(0.5);
  person.child = d.chance(0.08);
  Proportions want;
  double biacromial_m;
  if (person.child) {
    s.height_m = d.uniform(1.05, 1.40);
    want = {0.176, 0.140, 0.104, 0.235};
    biacromial_m = want.biacromial * s.height_m - 0.03;
    s.build = d.uniform(0.8, 0.95);
    s.head_scale = d.uniform(1.02, 1.12);
  } else {
    // Stature: ANSUR II means and spreads (women 162.8 +- 6.4 cm, men 175.6 +- 6.9 cm), kept
    // in the 1.45..1.95 m a robot's users span.
    s.height_m =
        woman ? d.normal_in(1.628, 0.064, 1.45, 1.95) : d.normal_in(1.756, 0.069, 1.45, 1.95);
    want.biacromial = woman ? 0.224 : 0.236;
    biacromial_m = want.biacromial * s.height_m - 0.05;
    s.build = std::clamp(std::exp(d.normal(0.0, 0.11)), 0.8, 1.35);
    s.head_scale = std::clamp(d.normal(1.0, 0.04), 0.9, 1.12);
  }
  // Each segment relative to the file's own skeleton: the proportion wanted over the file's
  // proportion, times the person's own deviation (ANSUR II's segment lengths vary about 3 %
  // beyond what stature explains, the shoulder breadth about 4.5 %).
  const double H = facts.natural_height_m;
  const auto ratio = [&](double want_ratio, double file_length, double cv) {
    return std::clamp(want_ratio * H / std::max(file_length, 1e-3) * d.normal(1.0, cv), 0.55, 1.75);
  };
  SegmentScales& g = person.segments;
  g.upper_arm = ratio(want.upper_arm, facts.upper_arm, 0.03);
  g.forearm = ratio(want.forearm, facts.forearm, 0.03);
  g.hand = ratio(want.hand, facts.hand, 0.03);
  g.shoulder_breadth = ratio(biacromial_m / s.height_m, facts.shoulder_breadth, 0.045);
  g.torso = std::clamp(d.normal(1.0, 0.035), 0.85, 1.15);
  g.neck = std::clamp(d.normal(person.child ? 0.9 : 1.0, 0.05), 0.75, 1.2);
  g.leg = std::clamp(d.normal(person.child ? 0.9 : 1.0, 0.035), 0.75, 1.15);

  person.skin_type = 1 + d.index(6);
  s.skin_bgr = skin_colour(d, person.skin_type);
  // Hair: colour, then style (bald mostly men, long mostly women).
  static constexpr Bgr kHair[] = {{20, 20, 25},  {30, 45, 70},    {45, 75, 110},  {110, 170, 210},
                                  {40, 70, 150}, {150, 150, 152}, {215, 215, 212}};
  const int hair = person.child ? d.index(5) : d.weighted({0.3, 0.25, 0.15, 0.1, 0.05, 0.1, 0.05});
  s.hair_bgr = jitter(d, kHair[hair], 6);
  const double bald = person.child ? 0.0 : woman ? 0.02 : 0.18;
  const double long_hair = woman ? 0.6 : 0.1;
  const double style = d.uniform();
  s.hair = style < bald               ? HairStyle::kBald
           : style < bald + long_hair ? HairStyle::kLong
                                      : HairStyle::kShort;
  s.glasses = d.chance(person.child ? 0.1 : 0.28);
  s.glasses_bgr = d.chance(0.7) ? jitter(d, {25, 25, 25}, 5) : cloth_colour(d);
  // Clothes.
  s.shirt.base_bgr = cloth_colour(d);
  s.shirt.accent_bgr = cloth_colour(d);
  s.shirt.pattern = static_cast<ClothPattern>(d.weighted({0.45, 0.2, 0.15, 0.2}));
  s.shirt.stripe_period_m = d.uniform(0.02, 0.12);
  s.shirt.stripe_duty = d.uniform(0.2, 0.6);
  s.shirt.sleeves = d.chance(0.4) ? SleeveLength::kShort : SleeveLength::kLong;
  s.jacket = d.chance(0.22);
  s.jacket_bgr = cloth_colour(d);
  s.trousers_bgr = d.chance(0.5) ? hsv_bgr(d.uniform(200, 235), d.uniform(0.3, 0.7),
                                           d.uniform(0.2, 0.55))  // denim
                                 : cloth_colour(d);
  s.shoes_bgr = d.chance(0.6) ? jitter(d, {30, 30, 32}, 8) : cloth_colour(d);
  s.description = std::string(person.child ? "child"
                              : woman      ? "woman"
                                           : "man") +
                  ", " + std::to_string(static_cast<int>(std::lround(s.height_m * 100))) +
                  " cm, skin type " + std::to_string(person.skin_type);
  return person;
}

SurfaceConfig photo_surface(Draw& d, const std::string& photo) {
  SurfaceConfig s;
  s.pattern = SurfacePattern::kPhoto;
  s.photo = photo;
  const double v = d.uniform(200, 255);
  s.bgr = {v, v, v};
  return s;
}

// A wall surface of the wanted kind.
SurfaceConfig wall_surface(Draw& d, const std::string& room) {
  SurfaceConfig s;
  if (room == "skin_like") {
    // Beige, peach, tan and wood-brown walls: the colours a skin model lets through.
    s.skin_like = true;
    const Bgr c = skin_colour(d, 1 + d.index(5));
    s.bgr = c;
    s.accent_bgr = jitter(d, {c[0] * 0.8, c[1] * 0.8, c[2] * 0.85}, 5);
    s.pattern = static_cast<SurfacePattern>(
        std::array{SurfacePattern::kPlain, SurfacePattern::kWood,
                   SurfacePattern::kNoise}[static_cast<std::size_t>(d.index(3))]);
    s.period_m = d.uniform(0.05, 0.4);
  } else if (room == "high_texture") {
    s.bgr = cloth_colour(d);
    s.accent_bgr = cloth_colour(d);
    s.pattern = static_cast<SurfacePattern>(
        std::array{SurfacePattern::kBricks, SurfacePattern::kNoise,
                   SurfacePattern::kChecks}[static_cast<std::size_t>(d.index(3))]);
    s.period_m =
        s.pattern == SurfacePattern::kBricks ? d.uniform(0.12, 0.3) : d.uniform(0.02, 0.12);
  } else {
    // Plain rooms: painted walls, faint stripes or wood panelling.
    const double v = d.uniform(120, 240);
    s.bgr = jitter(d, {v, v, v}, 18);
    s.accent_bgr = jitter(d, {0.88 * v, 0.88 * v, 0.88 * v}, 10);
    s.pattern = static_cast<SurfacePattern>(
        std::array{SurfacePattern::kPlain, SurfacePattern::kStripes,
                   SurfacePattern::kWood}[static_cast<std::size_t>(d.weighted({0.6, 0.25, 0.15}))]);
    s.period_m = d.uniform(0.1, 0.5);
  }
  return s;
}

SceneObjectConfig quad(const std::string& name, std::array<double, 3> centre,
                       std::array<double, 3> size, double yaw, const SurfaceConfig& surface) {
  SceneObjectConfig o;
  o.name = name;
  o.kind = SceneObjectKind::kQuad;
  o.centre = centre;
  o.size = size;
  o.yaw_rad = yaw;
  o.surface = surface;
  return o;
}

SceneObjectConfig box(const std::string& name, std::array<double, 3> centre,
                      std::array<double, 3> size, double yaw, const SurfaceConfig& surface) {
  SceneObjectConfig o = quad(name, centre, size, yaw, surface);
  o.kind = SceneObjectKind::kBox;
  return o;
}

SurfaceConfig furniture_surface(Draw& d, const WorldPool& pool) {
  SurfaceConfig s;
  switch (d.weighted({0.4, 0.3, 0.3})) {
    case 0:
      s.pattern = SurfacePattern::kWood;
      s.bgr = hsv_bgr(d.uniform(18, 35), d.uniform(0.4, 0.75), d.uniform(0.3, 0.75));
      s.accent_bgr = {s.bgr[0] * 0.65, s.bgr[1] * 0.65, s.bgr[2] * 0.65};
      s.period_m = d.uniform(0.03, 0.08);
      s.skin_like = true;
      break;
    case 1:
      s = photo_surface(d, pool.photos[static_cast<std::size_t>(d.index(pool.photos.size()))]);
      break;
    default:
      s.pattern = SurfacePattern::kPlain;
      s.bgr = cloth_colour(d);
      break;
  }
  return s;
}

}  // namespace

void BenchmarkSplitConfig::validate() const {
  if (motions.empty()) throw config::ConfigError("motions: a split needs at least one motion");
  if (photos.empty()) throw config::ConfigError("photos: a split needs at least one photograph");
  for (const std::string& m : motions) {
    if (m.rfind(kProcedural, 0) == 0) {
      const auto names = procedural_motion_names();
      if (std::find(names.begin(), names.end(), m.substr(kProcedural.size())) == names.end()) {
        throw config::ConfigError("motions: unknown procedural motion '" + m + "'");
      }
    }
  }
}

fs::path benchmark_split_file(const fs::path& config_dir, const std::string& name) {
  if (name.size() > 5 && name.substr(name.size() - 5) == ".yaml") return name;
  return config_dir / "benchmark" / (name + ".yaml");
}

BenchmarkSplitConfig load_benchmark_split(const fs::path& config_dir, const std::string& name) {
  const fs::path file = benchmark_split_file(config_dir, name);
  if (!fs::exists(file)) {
    std::string names;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(config_dir / "benchmark", ec)) {
      if (e.path().extension() == ".yaml") {
        names += (names.empty() ? "" : ", ") + e.path().stem().string();
      }
    }
    throw config::ConfigError(
        "benchmark split '" + name + "': " + file.string() +
        " does not exist; the splits are: " + (names.empty() ? "(none found)" : names));
  }
  return config::load<BenchmarkSplitConfig>(file);
}

WorldPool make_pool(const BenchmarkSplitConfig& split, const fs::path& motions_dir,
                    const fs::path& config_dir) {
  WorldPool pool;
  pool.motions = split.motions;
  pool.photos = split.photos;
  pool.motions_dir = motions_dir;
  pool.skeletons_dir = config_dir / "skeletons";
  return pool;
}

const std::vector<std::string>& real_photographs() {
  static const std::vector<std::string> kPhotos = {"HappyFish.jpg",    "aero1.jpg",
                                                   "aero3.jpg",        "aloeL.jpg",
                                                   "aloeR.jpg",        "apple.jpg",
                                                   "baboon.jpg",       "basketball1.png",
                                                   "basketball2.png",  "blox.jpg",
                                                   "board.jpg",        "box.png",
                                                   "box_in_scene.png", "building.jpg",
                                                   "butterfly.jpg",    "chicky_512.png",
                                                   "ela_original.jpg", "fruits.jpg",
                                                   "graf1.png",        "graf3.png",
                                                   "home.jpg",         "left.jpg",
                                                   "left01.jpg",       "left02.jpg",
                                                   "left03.jpg",       "left04.jpg",
                                                   "left05.jpg",       "left06.jpg",
                                                   "left07.jpg",       "left08.jpg",
                                                   "left09.jpg",       "left11.jpg",
                                                   "left12.jpg",       "left13.jpg",
                                                   "left14.jpg",       "leuvenA.jpg",
                                                   "leuvenB.jpg",      "licenseplate_motion.jpg",
                                                   "messi5.jpg",       "orange.jpg",
                                                   "pca_test1.jpg",    "right.jpg",
                                                   "right01.jpg",      "right02.jpg",
                                                   "right03.jpg",      "right04.jpg",
                                                   "right05.jpg",      "right06.jpg",
                                                   "right07.jpg",      "right08.jpg",
                                                   "right09.jpg",      "right11.jpg",
                                                   "right12.jpg",      "right13.jpg",
                                                   "right14.jpg",      "rubberwhale1.png",
                                                   "rubberwhale2.png", "smarties.png",
                                                   "squirrel_cls.jpg", "starry_night.jpg",
                                                   "stuff.jpg",        "sudoku.png",
                                                   "text_defocus.jpg", "text_motion.jpg"};
  return kPhotos;
}

std::array<double, 3> bgr_to_lab(const std::array<double, 3>& bgr) {
  const double r = srgb_to_linear(bgr[2] / 255.0), g = srgb_to_linear(bgr[1] / 255.0),
               b = srgb_to_linear(bgr[0] / 255.0);
  const double X = 0.4124564 * r + 0.3575761 * g + 0.1804375 * b;
  const double Y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
  const double Z = 0.0193339 * r + 0.1191920 * g + 0.9503041 * b;
  const auto f = [](double t) {
    return t > 216.0 / 24389.0 ? std::cbrt(t) : (24389.0 / 27.0 * t + 16.0) / 116.0;
  };
  const double fx = f(X / kWhiteX), fy = f(Y / kWhiteY), fz = f(Z / kWhiteZ);
  return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

std::array<double, 3> lab_to_bgr(const std::array<double, 3>& lab) {
  const double fy = (lab[0] + 16.0) / 116.0;
  const double fx = fy + lab[1] / 500.0;
  const double fz = fy - lab[2] / 200.0;
  const auto finv = [](double t) {
    return t * t * t > 216.0 / 24389.0 ? t * t * t : (116.0 * t - 16.0) * 27.0 / 24389.0;
  };
  const double X = kWhiteX * finv(fx), Y = kWhiteY * finv(fy), Z = kWhiteZ * finv(fz);
  const double r = 3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z;
  const double g = -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z;
  const double b = 0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z;
  const auto to8 = [](double c) {
    return std::clamp(255.0 * linear_to_srgb(std::clamp(c, 0.0, 1.0)), 0.0, 255.0);
  };
  return {to8(b), to8(g), to8(r)};
}

int phototype_from_lab(const std::array<double, 3>& lab) {
  const double ita = std::atan2(lab[0] - 50.0, lab[2]) * 180.0 / kPi;
  if (ita > 55.0) return 1;
  if (ita > 41.0) return 2;
  if (ita > 28.0) return 3;
  if (ita > 10.0) return 4;
  if (ita > -30.0) return 5;
  return 6;
}

RandomWorldSampler::RandomWorldSampler(WorldPool pool) : pool_(std::move(pool)) {
  if (pool_.motions.empty() || pool_.photos.empty()) {
    throw std::invalid_argument(
        "RandomWorldSampler: the pool needs at least one motion and one photograph");
  }
  for (const std::string& m : pool_.motions) facts_.push_back(measure_motion(m, pool_));
}

RandomWorldSampler::~RandomWorldSampler() = default;
RandomWorldSampler::RandomWorldSampler(RandomWorldSampler&&) noexcept = default;

WorldConfig sample_random_world(uint64_t seed, const WorldPool& pool) {
  return RandomWorldSampler(pool).sample(seed);
}

WorldConfig RandomWorldSampler::sample(uint64_t seed) const {
  const WorldPool& pool = pool_;

  WorldConfig w;
  w.seed = seed;
  w.scene_name = "random";
  w.subject_id = 1;

  // The motion: any of the pool's, from anywhere in its clip, mirrored half the time.
  Draw dm(seed, kMotionStream);
  const std::size_t motion_index = static_cast<std::size_t>(dm.index(pool.motions.size()));
  const std::string& motion = pool.motions[motion_index];
  const MotionFacts& facts = facts_[motion_index];
  w.motion = motion_source(motion, pool);
  w.procedural_duration_s = 20.0;
  w.placement.start_s = dm.uniform(0.0, std::max(0.0, facts.duration_s));
  w.placement.mirror = dm.chance(0.5);

  // The person.
  Draw dp(seed, kPersonStream);
  const Person person = draw_person(dp, facts);
  w.subject = person.subject;
  w.placement.segments = person.segments;
  w.placement.subject_height_m = person.subject.height_m;
  w.tags.skin_type = person.skin_type;
  w.tags.person = person.child ? "child" : "adult";

  // Where the person stands: 1.2-4 m away, off-centre, now and then partly out of the frame
  // (the default head sees 60 degrees across, +-0.58 m per metre of distance).
  Draw dl(seed, kLightStream);
  PlacementConfig& pl = w.placement;
  pl.distance_m = dl.uniform(1.2, 4.0);
  const double half_view = 0.577 * pl.distance_m;
  pl.lateral_m = dl.chance(0.12) ? (dl.chance(0.5) ? 1 : -1) * dl.uniform(0.45, 0.7) * half_view
                                 : dl.uniform(-0.3, 0.3) * half_view;
  pl.heading_rad = dl.normal_in(0.0, 0.3, -0.9, 0.9);
  pl.camera_height_m = dl.uniform(1.1, 1.6);
  // A walk is placed by its mean pelvis; over the clip window it must stay in front of the
  // head (no closer than kNearestApproachM), and the back wall behind its farthest point.
  auto depth_range = pelvis_depth_range(w.motion, pool, pl, kClipWindowS);
  for (int redraw = 0; redraw < 8 && depth_range.second - depth_range.first > kMaxWalkDepthSpanM;
       ++redraw) {
    pl.start_s = dm.uniform(0.0, std::max(0.0, facts.duration_s));
    depth_range = pelvis_depth_range(w.motion, pool, pl, kClipWindowS);
  }
  const auto [near_z, far_z] = depth_range;
  const double farthest_behind = far_z - pl.distance_m;  // of the mean pelvis, m
  if (near_z < kNearestApproachM) pl.distance_m += kNearestApproachM - near_z;

  // Light and camera.
  RenderConfig& r = w.render;
  CameraEffectsConfig& e = r.effects;
  e.brightness = dl.log_uniform(0.6, 1.5);
  e.colour_temperature_k = dl.uniform(2700.0, 6500.0);
  e.white_balance_correction = dl.uniform(0.5, 0.95);
  if (dl.chance(0.25)) {
    e.flicker_amplitude = dl.uniform(0.02, 0.12);
    e.flicker_hz = dl.chance(0.5) ? 100.0 : 120.0;
  }
  e.gain_drift = dl.uniform(0.0, 0.1);
  e.white_balance_drift = dl.uniform(0.0, 0.08);
  e.read_noise = dl.uniform(0.8, 4.0);
  e.shot_noise = dl.uniform(0.02, 0.12);
  e.right_exposure = dl.uniform(0.88, 1.08);
  e.vignetting = dl.uniform(0.0, 0.3);
  r.exposure_s = dl.uniform(0.004, 0.02);
  r.optics_blur_px = dl.uniform(0.3, 1.0);
  // A head calibrated some time ago: the right camera off by about a pixel (f = 554 px).
  for (int i = 0; i < 3; ++i) {
    r.right_camera_rotation_error_rad[i] = std::clamp(dl.normal(0.0, 0.001), -0.004, 0.004);
    r.right_camera_translation_error_m[i] = std::clamp(dl.normal(0.0, 0.001), -0.004, 0.004);
  }
  SceneConfig& sc = w.scene;
  sc.photo_dir = pool.photo_dir.string();
  sc.light.direction = {dl.uniform(-1.0, 1.0), -dl.uniform(0.3, 1.0), dl.uniform(0.1, 0.9)};
  sc.light.ambient = dl.uniform(0.3, 0.75);
  sc.light.diffuse = dl.uniform(0.25, 0.8);

  // The room, in the stage frame (origin on the floor under the person, z away from the
  // camera): a back wall 1-5 m behind the person, side walls, floor, maybe a ceiling.
  Draw dr(seed, kRoomStream);
  const auto photo = [&] {
    return pool.photos[static_cast<std::size_t>(dr.index(pool.photos.size()))];
  };
  const int room_kind = dr.weighted({0.3, 0.3, 0.2, 0.2});
  w.tags.room = std::array{"photo", "plain", "high_texture", "skin_like"}[room_kind];
  double wall_z = std::max(dr.uniform(1.0, 5.0), farthest_behind + 0.8);
  // A bystander stands between the person and the wall: the wall makes room for them.
  Draw db(seed, kByStream);
  const int bystander_kind = db.weighted({0.8, 0.12, 0.08});
  double bystander_behind = 0, bystander_side = 0;
  if (bystander_kind > 0) {
    bystander_behind = db.uniform(0.6, 2.0);
    bystander_side = (db.chance(0.5) ? 1 : -1) * db.uniform(0.5, 1.4);
    wall_z = std::max(wall_z, bystander_behind + 0.8);
  }
  const double view_depth = pl.distance_m + wall_z;
  const double room_half_width = std::max(dr.uniform(1.5, 4.0), std::fabs(pl.lateral_m) + 1.0);
  const double ceiling = dr.chance(0.6) ? dr.uniform(2.4, 3.2) : 0.0;
  const double wall_height = ceiling > 0 ? ceiling : 3.5;
  sc.description = "random room " + std::to_string(seed) + " (" + w.tags.room + ")";
  sc.void_bgr = jitter(dr, {150, 160, 170}, 30);
  sc.floor.pattern = static_cast<SurfacePattern>(
      std::array{SurfacePattern::kWood, SurfacePattern::kPlain, SurfacePattern::kChecks,
                 SurfacePattern::kNoise}[static_cast<std::size_t>(dr.index(4))]);
  sc.floor.bgr = cloth_colour(dr);
  sc.floor.accent_bgr =
      jitter(dr, {sc.floor.bgr[0] * 0.7, sc.floor.bgr[1] * 0.7, sc.floor.bgr[2] * 0.7}, 5);
  sc.floor.period_m = dr.uniform(0.08, 0.5);
  sc.ceiling_height_m = ceiling;
  sc.ceiling.bgr = jitter(dr, {210, 212, 214}, 10);
  const double wall_width = 2.0 * (0.6 * view_depth + room_half_width + 1.0);
  const SurfaceConfig back = wall_surface(dr, room_kind == 0 ? "plain" : w.tags.room);
  sc.objects.push_back(
      quad("back wall", {0.0, wall_height / 2, wall_z}, {wall_width, wall_height, 0}, 0.0, back));
  if (room_kind == 0) {
    // A photograph mural covering the wall behind the person.
    const double mw = dr.uniform(2.0, 4.0);
    sc.objects.push_back(
        quad("photo mural", {dr.uniform(-0.5, 0.5), dr.uniform(1.1, 1.6), wall_z - 0.01},
             {mw, mw * dr.uniform(0.55, 0.8), 0}, 0.0, photo_surface(dr, photo())));
  }
  for (int side : {-1, 1}) {
    SurfaceConfig s = wall_surface(dr, dr.chance(0.5) ? "plain" : w.tags.room);
    if (dr.chance(0.3)) s = photo_surface(dr, photo());
    const double length = wall_z + pl.distance_m + 1.0;
    sc.objects.push_back(quad(side < 0 ? "left wall" : "right wall",
                              {side * room_half_width, wall_height / 2, wall_z - length / 2},
                              {length, wall_height, 0}, side * kPi / 2, s));
  }
  // Pictures on the back wall, a doorway, furniture along the walls.
  const int posters = dr.index(4);
  for (int i = 0; i < posters; ++i) {
    const double pw = dr.uniform(0.4, 1.4);
    sc.objects.push_back(quad("picture " + std::to_string(i),
                              {dr.uniform(-room_half_width + 0.5, room_half_width - 0.5),
                               dr.uniform(1.0, 2.0), wall_z - 0.015 - 0.001 * i},
                              {pw, pw * dr.uniform(0.6, 1.0), 0}, 0.0, photo_surface(dr, photo())));
  }
  if (dr.chance(0.2)) {
    SurfaceConfig dark;
    dark.bgr = jitter(dr, {30, 30, 35}, 10);
    sc.objects.push_back(quad(
        "doorway", {dr.uniform(-room_half_width + 0.6, room_half_width - 0.6), 1.03, wall_z - 0.02},
        {0.9, 2.05, 0}, 0.0, dark));
  }
  const int furniture = dr.index(4);
  for (int i = 0; i < furniture; ++i) {
    const double fw = dr.uniform(0.4, 1.2), fh = dr.uniform(0.4, 1.8), fd = dr.uniform(0.3, 0.6);
    // Along the back wall or to the side of the person, never between them and the camera.
    const double side = dr.chance(0.5) ? 1 : -1;
    const double x = side * dr.uniform(0.7, std::max(0.8, room_half_width - fw / 2));
    const double z = dr.uniform(0.3, std::max(0.4, wall_z - fd / 2 - 0.05));
    sc.objects.push_back(box("furniture " + std::to_string(i), {x, fh / 2, z}, {fw, fh, fd},
                             dr.uniform(-0.4, 0.4), furniture_surface(dr, pool)));
  }

  // What hides part of the person: a table or a chair back before them, or an object in hand.
  const int occlusion = dr.weighted({0.6, 0.17, 0.11, 0.12});
  w.tags.occlusion = std::array{"none", "table", "chair", "held_object"}[occlusion];
  if (occlusion == 1) {
    const double depth = dr.uniform(0.6, 0.9);
    const double height = dr.uniform(0.72, 0.78);
    sc.objects.push_back(box(
        "table", {dr.uniform(-0.2, 0.2), height / 2, -(0.35 + depth / 2 + dr.uniform(0.0, 0.3))},
        {dr.uniform(1.0, 1.6), height, depth}, dr.uniform(-0.2, 0.2), furniture_surface(dr, pool)));
  } else if (occlusion == 2) {
    const double height = dr.uniform(0.85, 1.0);
    sc.objects.push_back(
        box("chair back", {dr.uniform(-0.2, 0.2), height / 2 + 0.2, -dr.uniform(0.3, 0.5)},
            {0.45, height - 0.4, 0.05}, dr.uniform(-0.3, 0.3), furniture_surface(dr, pool)));
  } else if (occlusion == 3) {
    HeldObjectConfig& o = w.subject.held_object;
    o.hand = dr.chance(0.5) ? HeldHand::kLeft : HeldHand::kRight;
    o.size = {dr.uniform(0.05, 0.12), dr.uniform(0.1, 0.3), dr.uniform(0.05, 0.12)};
    o.bgr = cloth_colour(dr);
  }

  // A second person, standing or walking, behind and to the side.
  w.tags.bystander = std::array{"none", "standing", "walking"}[bystander_kind];
  if (bystander_kind > 0) {
    std::vector<std::size_t> candidates;
    for (std::size_t i = 0; i < pool.motions.size(); ++i) {
      if (facts_[i].walks == (bystander_kind == 2)) candidates.push_back(i);
    }
    if (candidates.empty()) {
      for (std::size_t i = 0; i < pool.motions.size(); ++i) candidates.push_back(i);
    }
    const std::size_t bi = candidates[static_cast<std::size_t>(db.index(candidates.size()))];
    const std::string& bm = pool.motions[bi];
    const MotionFacts& bf = facts_[bi];
    const Person other = draw_person(db, bf);
    BystanderConfig b;
    b.motion = motion_source(bm, pool);
    b.subject = other.subject;
    b.placement = pl;
    b.placement.segments = other.segments;
    b.placement.subject_height_m = other.subject.height_m;
    b.placement.distance_m = pl.distance_m + bystander_behind;
    b.placement.lateral_m = pl.lateral_m + bystander_side;
    b.placement.heading_rad =
        bystander_kind == 2 ? db.uniform(-2.0, 2.0) : db.normal_in(0.0, 0.5, -1.5, 1.5);
    b.placement.start_s = db.uniform(0.0, std::max(0.0, bf.duration_s));
    b.placement.mirror = db.chance(0.5);
    const double b_near = pelvis_depth_range(b.motion, pool, b.placement, kClipWindowS).first;
    if (b_near < kNearestApproachM) b.placement.distance_m += kNearestApproachM - b_near;
    w.bystanders.push_back(b);
  }
  w.validate();
  return w;
}

}  // namespace hmc::sim
