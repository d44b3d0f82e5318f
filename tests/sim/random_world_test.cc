// The random-world sampler and the benchmark splits (issue 25): every draw inside its
// documented range, every photograph and motion of a pool reachable, the same seed giving the
// same world and the same images, and the dev and test splits sharing no motion, photograph,
// seed or person.
#include "sim/synth/random_world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "model/calibration.h"
#include "sim/synth/synthetic_world.h"
#include "sim/world/motion.h"

namespace hmc::sim {
namespace {

namespace fs = std::filesystem;

const fs::path kConfigDir = fs::path(HMC_SOURCE_DIR) / "config";

fs::path motions_dir() {
  const char* env = std::getenv("HMC_DATA_DIR");
  return fs::path(env != nullptr ? env : HMC_DEFAULT_DATA_DIR) / "motions";
}

// One sampler per split for the whole test program: measuring the motions is the slow part.
const RandomWorldSampler& sampler(const std::string& name) {
  static std::map<std::string, RandomWorldSampler> samplers;
  auto it = samplers.find(name);
  if (it == samplers.end()) {
    it = samplers
             .emplace(name, RandomWorldSampler(make_pool(load_benchmark_split(kConfigDir, name),
                                                         motions_dir(), kConfigDir)))
             .first;
  }
  return it->second;
}

// The pool's name of a world's motion (a BVH file name or "procedural:NAME").
std::string motion_name(const std::string& motion) {
  if (motion.rfind("procedural:", 0) == 0) return motion;
  return fs::path(motion).filename().string();
}

std::set<std::string> photos_of(const WorldConfig& w) {
  std::set<std::string> out;
  for (const SceneObjectConfig& o : w.scene.objects) {
    if (o.surface.pattern == SurfacePattern::kPhoto) out.insert(o.surface.photo);
  }
  return out;
}

TEST(RandomWorld, SameSeedGivesTheSameWorldAndAnotherSeedAnother) {
  const RandomWorldSampler& pool = sampler("dev");
  const std::string a = config::dump(pool.sample(1001));
  EXPECT_EQ(a, config::dump(pool.sample(1001)));
  EXPECT_NE(a, config::dump(pool.sample(1002)));
}

TEST(RandomWorld, DrawsStayInsideTheirRangesAndCoverThem) {
  const RandomWorldSampler& pool = sampler("dev");
  std::map<int, int> skin_types;
  std::set<std::string> rooms, occlusions, bystanders, people;
  double min_distance = 10, max_distance = 0, min_adult = 3, max_adult = 0;
  double min_temp = 1e9, max_temp = 0;
  int mirrored = 0, bald = 0, glasses = 0, jackets = 0, held = 0, short_sleeves = 0;
  const int n = 300;
  for (int s = 0; s < n; ++s) {
    const WorldConfig w = pool.sample(static_cast<uint64_t>(50000 + s));
    ASSERT_NO_THROW(config::load_string<WorldConfig>(config::dump(w))) << "seed " << 50000 + s;
    const PlacementConfig& p = w.placement;
    EXPECT_GE(p.distance_m, 1.2);
    EXPECT_LE(p.distance_m, 4.0);
    min_distance = std::min(min_distance, p.distance_m);
    max_distance = std::max(max_distance, p.distance_m);
    EXPECT_GE(w.tags.skin_type, 1);
    EXPECT_LE(w.tags.skin_type, 6);
    ++skin_types[w.tags.skin_type];
    // The tag is what the colour's ITA says, so the breakdown bins by measured colour.
    EXPECT_EQ(phototype_from_lab(bgr_to_lab(w.subject.skin_bgr)), w.tags.skin_type)
        << "seed " << 50000 + s;
    EXPECT_EQ(p.subject_height_m, w.subject.height_m);
    if (w.tags.person == "adult") {
      EXPECT_GE(w.subject.height_m, 1.45);
      EXPECT_LE(w.subject.height_m, 1.95);
      min_adult = std::min(min_adult, w.subject.height_m);
      max_adult = std::max(max_adult, w.subject.height_m);
    } else {
      EXPECT_EQ(w.tags.person, "child");
      EXPECT_LT(w.subject.height_m, 1.45);
    }
    const double k = w.render.effects.colour_temperature_k;
    EXPECT_GE(k, 2700);
    EXPECT_LE(k, 6500);
    min_temp = std::min(min_temp, k);
    max_temp = std::max(max_temp, k);
    for (double e : w.render.right_camera_rotation_error_rad) EXPECT_LE(std::fabs(e), 0.004);
    // The wall behind the person is 1-5 m behind them (more with a bystander in between).
    const SceneObjectConfig& back = w.scene.objects.front();
    EXPECT_EQ(back.name, "back wall");
    EXPECT_GE(back.centre[2], 1.0);
    EXPECT_LE(back.centre[2], 5.0);
    EXPECT_EQ(w.bystanders.size(), w.tags.bystander == "none" ? 0u : 1u);
    rooms.insert(w.tags.room);
    occlusions.insert(w.tags.occlusion);
    bystanders.insert(w.tags.bystander);
    people.insert(w.tags.person);
    mirrored += p.mirror;
    bald += w.subject.hair == HairStyle::kBald;
    glasses += w.subject.glasses;
    jackets += w.subject.jacket;
    held += w.subject.held_object.hand != HeldHand::kNone;
    short_sleeves += w.subject.shirt.sleeves == SleeveLength::kShort;
  }
  // Every phototype, room kind, occlusion, bystander kind and a child now and then.
  EXPECT_EQ(skin_types.size(), 6u);
  for (const auto& [type, count] : skin_types) EXPECT_GT(count, n / 12) << "type " << type;
  EXPECT_EQ(rooms, (std::set<std::string>{"photo", "plain", "high_texture", "skin_like"}));
  EXPECT_EQ(occlusions, (std::set<std::string>{"none", "table", "chair", "held_object"}));
  EXPECT_EQ(bystanders, (std::set<std::string>{"none", "standing", "walking"}));
  EXPECT_EQ(people, (std::set<std::string>{"adult", "child"}));
  EXPECT_LT(min_distance, 1.4);
  EXPECT_GT(max_distance, 3.8);
  EXPECT_LT(min_adult, 1.55);
  EXPECT_GT(max_adult, 1.85);
  EXPECT_LT(min_temp, 3000);
  EXPECT_GT(max_temp, 6200);
  for (int count : {mirrored, bald, glasses, jackets, held, short_sleeves}) {
    EXPECT_GT(count, n / 50);
    EXPECT_LT(count, n - n / 50);
  }
}

// Walks are placed by their mean pelvis; the clip's first 5 s must keep the person in front
// of the head, in the stereo range, and the back wall behind them (test-2006/2022/2029 once
// walked through the camera).
TEST(RandomWorld, AWalkStaysInFrontOfTheHeadAndBeforeTheWall) {
  const RandomWorldSampler& pool = sampler("test");
  int walks_checked = 0;
  for (uint64_t seed :
       {2006, 2020, 2022, 2029, 2001, 2017, 2032, 60000, 60001, 60002, 60003, 60004, 60005}) {
    const WorldConfig w = pool.sample(seed);
    const Motion m = open_world_motion(w.motion, kConfigDir / "skeletons", w.placement, "", 20.0);
    MotionFrame f;
    double near = 1e9, far = -1e9;
    for (double t = 0; t <= 5.0; t += 0.05) {
      m.sample(t, f);
      near = std::min(near, f.points[kPTorso].z());
      far = std::max(far, f.points[kPTorso].z());
    }
    EXPECT_GE(near, 1.0 - 0.03) << "seed " << seed << " " << w.motion;
    // And within the stereo range: a walk spanning more depth starts elsewhere (test-2020 was
    // pushed back to a mean of 6 m).
    EXPECT_LE(far, 5.5) << "seed " << seed << " " << w.motion;
    const SceneObjectConfig& back = w.scene.objects.front();
    ASSERT_EQ(back.name, "back wall");
    EXPECT_GE(w.placement.distance_m + back.centre[2], far + 0.8 - 0.02) << "seed " << seed;
    walks_checked += far - near > 0.8;
  }
  EXPECT_GE(walks_checked, 3);  // the three that once came too close are walks
}

TEST(RandomWorld, EveryPhotographAndMotionOfAPoolIsReachable) {
  for (const std::string split : {"dev", "test"}) {
    const RandomWorldSampler& pool = sampler(split);
    std::set<std::string> motions, photos;
    for (int s = 0; s < 400; ++s) {
      const WorldConfig w = pool.sample(static_cast<uint64_t>(70000 + s));
      motions.insert(motion_name(w.motion));
      for (const BystanderConfig& b : w.bystanders) motions.insert(motion_name(b.motion));
      for (const std::string& p : photos_of(w)) photos.insert(p);
    }
    EXPECT_EQ(motions,
              std::set<std::string>(pool.pool().motions.begin(), pool.pool().motions.end()))
        << split;
    EXPECT_EQ(photos, std::set<std::string>(pool.pool().photos.begin(), pool.pool().photos.end()))
        << split;
  }
}

TEST(RandomWorld, SegmentsFollowTheAnthropometricProportions) {
  // The drawn segment scales bring the file's skeleton to Winter's proportions of stature: the
  // placed motion's upper arm is 0.186 of the stature within the person's few per cent.
  const RandomWorldSampler& pool = sampler("dev");
  int adults = 0;
  double ratio_sum = 0;
  for (int s = 0; s < 40; ++s) {
    const WorldConfig w = pool.sample(static_cast<uint64_t>(90000 + s));
    if (w.tags.person != "adult") continue;
    const bool procedural = w.motion.rfind("procedural:", 0) == 0;
    const Motion m = open_motion(procedural ? w.motion.substr(11) : w.motion,
                                 kConfigDir / "skeletons", w.placement, "", 20.0);
    MotionFrame f;
    m.sample(w.placement.start_s, f);
    const double upper_arm = (f.points[kPShoulderL] - f.points[kPElbowL]).norm();
    const double ratio = upper_arm / w.subject.height_m;
    EXPECT_GT(ratio, 0.15) << w.motion;
    EXPECT_LT(ratio, 0.22) << w.motion;
    ratio_sum += ratio;
    ++adults;
  }
  ASSERT_GT(adults, 20);
  EXPECT_NEAR(ratio_sum / adults, 0.186, 0.012);
}

TEST(RandomWorld, SkinColoursMatchTheirPhototypeBands) {
  // lab_to_bgr and bgr_to_lab are inverse to within 8-bit rounding, and the ITA bands order
  // light to dark skin.
  const std::array<double, 3> lab{61.0, 11.0, 16.5};
  const std::array<double, 3> back = bgr_to_lab(lab_to_bgr(lab));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(back[i], lab[i], 0.6);
  EXPECT_EQ(phototype_from_lab({72, 9, 11}), 1);
  EXPECT_EQ(phototype_from_lab({65, 10, 15}), 2);
  EXPECT_EQ(phototype_from_lab({55, 12, 18}), 4);
  EXPECT_EQ(phototype_from_lab({30, 10, 13}), 6);
}

TEST(BenchmarkSplits, DevAndTestShareNoMotionPhotographSeedOrPerson) {
  const BenchmarkSplitConfig dev = load_benchmark_split(kConfigDir, "dev");
  const BenchmarkSplitConfig test = load_benchmark_split(kConfigDir, "test");
  EXPECT_GE(dev.clips, 32);
  EXPECT_GE(test.clips, 32);
  for (const std::string& m : dev.motions) {
    EXPECT_EQ(std::count(test.motions.begin(), test.motions.end(), m), 0) << m;
  }
  for (const std::string& p : dev.photos) {
    EXPECT_EQ(std::count(test.photos.begin(), test.photos.end(), p), 0) << p;
  }
  const uint64_t dev_end = dev.first_seed + static_cast<uint64_t>(dev.clips);
  const uint64_t test_end = test.first_seed + static_cast<uint64_t>(test.clips);
  EXPECT_TRUE(dev_end <= test.first_seed || test_end <= dev.first_seed);
  // Every motion file and photograph exists, and together the splits use them all.
  std::set<std::string> photos(dev.photos.begin(), dev.photos.end());
  photos.insert(test.photos.begin(), test.photos.end());
  EXPECT_EQ(photos, std::set<std::string>(real_photographs().begin(), real_photographs().end()));
  std::set<std::string> bvh;
  for (const auto* split : {&dev, &test}) {
    for (const std::string& m : split->motions) {
      if (m.rfind("procedural:", 0) != 0) {
        EXPECT_TRUE(fs::exists(motions_dir() / m)) << m;
        bvh.insert(m);
      }
    }
  }
  int files = 0;
  for (const auto& e : fs::directory_iterator(motions_dir()))
    files += e.path().extension() == ".bvh";
  EXPECT_EQ(static_cast<int>(bvh.size()), files);
  // No person of one split is a person of the other: stature, skin and clothes all differ.
  std::set<std::string> dev_people;
  for (int k = 0; k < dev.clips; ++k) {
    dev_people.insert(config::dump(sampler("dev").sample(dev.first_seed + k).subject));
  }
  for (int k = 0; k < test.clips; ++k) {
    EXPECT_EQ(dev_people.count(config::dump(sampler("test").sample(test.first_seed + k).subject)),
              0u);
  }
}

TEST(BenchmarkSplits, AnUnknownSplitNamesTheSplitsThereAre) {
  try {
    load_benchmark_split(kConfigDir, "devv");
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dev, test"), std::string::npos) << e.what();
  }
}

TEST(RandomWorld, TheSameWorldRendersTheSameImages) {
  const RandomWorldSampler& pool = sampler("test");
  const WorldConfig w = pool.sample(2003);
  const model::StereoCalibration calib = model::default_stereo_calibration();
  StereoImages a, b;
  {
    SyntheticWorld world(w, calib, kConfigDir / "skeletons");
    world.render(3, 0.1, 0.0, 0.0, a);
  }
  {
    SyntheticWorld world(config::load_string<WorldConfig>(config::dump(w)), calib,
                         kConfigDir / "skeletons");
    world.render(3, 0.1, 0.0, 0.0, b);
  }
  ASSERT_FALSE(a.left.empty());
  EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0);
  // The person is in the picture: some pixels are skin or cloth.
  int person = 0;
  for (int y = 0; y < a.left_labels.rows; ++y) {
    for (int x = 0; x < a.left_labels.cols; ++x) {
      const auto l = static_cast<SurfaceLabel>(a.left_labels.at<uint8_t>(y, x));
      person += l == SurfaceLabel::kSkin || l == SurfaceLabel::kCloth;
    }
  }
  EXPECT_GT(person, 500);
}

}  // namespace
}  // namespace hmc::sim
