// Tests of the colour-free person detector (issue 26) on rendered stereo pairs: the synthetic
// world (sim::SyntheticWorld) rendered with the default camera effects, rectified by the
// cue pipeline's Preprocessor, and block-matched exactly as Blobs3DPrepare does. One person,
// two people (a bystander), an empty room, a skin-coloured wall and a textured wall 1 m behind
// the person. No timing here (bench/person_bench.cc measures the cost).
#include "cues/person/person_detector.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cues/person/silhouette.h"
#include "cues/preprocess/preprocessor.h"
#include "model/calibration.h"
#include "model/stereo_rig.h"
#include "sim/synth/synthetic_world.h"

namespace hmc::cues {
namespace {

namespace fs = std::filesystem;
const fs::path kConfigDir = fs::path(HMC_SOURCE_DIR) / "config";
constexpr double kCameraHeightM = 1.3;

struct Person {
  double distance_m = 2.5;
  double lateral_m = 0.0;
  int subject_id = 1;
  std::string motion = "procedural:reach";
};

sim::WorldConfig make_world(const Person& p, const std::string& scene = "plain") {
  sim::WorldConfig w;
  w.motion = p.motion;
  w.procedural_duration_s = 6.0;
  w.seed = 3;
  w.subject_id = p.subject_id;
  w.subject = sim::load_subject(kConfigDir, p.subject_id);
  w.placement.distance_m = p.distance_m;
  w.placement.lateral_m = p.lateral_m;
  w.placement.camera_height_m = kCameraHeightM;
  w.placement.subject_height_m = w.subject.height_m;
  w.scene_name = scene;
  w.scene = sim::load_scene_config(kConfigDir, scene);
  return w;
}

sim::BystanderConfig bystander_of(const Person& p) {
  const sim::WorldConfig w = make_world(p);
  sim::BystanderConfig b;
  b.motion = w.motion;
  b.procedural_duration_s = w.procedural_duration_s;
  b.placement = w.placement;
  b.subject = w.subject;
  return b;
}

// The point the region's centroid should be near: midway between the pelvis and the chest.
Eigen::Vector3d torso_W(const sim::MotionFrame& f) {
  return 0.5 * (f.points[sim::kPTorso] + f.points[sim::kPChest]);
}

struct Shot {
  PreprocessedFrame frame;
  cv::Mat disparity;
  PersonInput input;
  std::vector<Eigen::Vector3d> truth_C;  ///< torso points, the main person first
  sim::Points points_C;                  ///< every point of the main person, C, m
};

class PersonDetectorTest : public ::testing::Test {
 protected:
  PersonDetectorTest()
      : calib_(model::default_stereo_calibration()), rig_(calib_, cv::Size(320, 240)) {}

  // Renders `world` at t and prepares the detector's input; `others` are worlds whose main
  // person stands where a bystander of `world` does, for their truth.
  Shot shoot(const sim::WorldConfig& world, const std::vector<sim::WorldConfig>& others = {},
             double t_s = 0.5, bool give_floor = true) {
    sim::SyntheticWorld sw(world, calib_, kConfigDir / "skeletons");
    sim::StereoImages images;
    sw.render(0, t_s, 0.0, 0.0, images);
    StereoFrame in;
    in.left = images.left;
    in.right = images.right;
    Shot s;
    Preprocessor pre(rig_);
    pre.process(in, s.frame);
    // As Blobs3DPrepare (3d.body_depth_disparities 48, body_depth_block_px 11).
    cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(48, 11);
    bm->setTextureThreshold(10);
    bm->setUniquenessRatio(10);
    bm->compute(s.frame.grey_left, s.frame.grey_right, s.disparity);
    // Without a PTU, W is the unrectified left camera (y down); the floor is camera height
    // below it.
    model::FloorPlane floor;
    floor.point_W = Eigen::Vector3d(0.0, kCameraHeightM, 0.0);
    floor.up_W = Eigen::Vector3d(0.0, -1.0, 0.0);
    s.input.disparity = s.disparity;
    s.input.fx = rig_.fx();
    s.input.fy = rig_.fy();
    s.input.cx = rig_.cx();
    s.input.cy = rig_.cy();
    s.input.fx_baseline = rig_.fx() * rig_.baseline_m();
    if (give_floor) s.input.floor_C = floor_in_camera(floor, s.frame.T_W_C);
    const Eigen::Isometry3d T_C_W = s.frame.T_W_C.inverse();
    sim::MotionFrame f;
    sw.points(t_s, f);
    s.truth_C.push_back(T_C_W * torso_W(f));
    s.points_C = f.points;
    for (Eigen::Vector3d& q : s.points_C) q = T_C_W * q;
    for (const sim::WorldConfig& o : others) {
      sim::SyntheticWorld ow(o, calib_, kConfigDir / "skeletons");
      ow.points(t_s, f);
      s.truth_C.push_back(T_C_W * torso_W(f));
    }
    return s;
  }

  static std::string describe(const PersonMeasurement& m) {
    std::string out;
    for (const PersonCandidate& c : m.candidates) {
      char line[256];
      std::snprintf(line, sizeof line,
                    "  score %.2f at (%.2f %.2f %.2f) h %.2f w %.2f dz %.2f vis %.2f ratio %.2f "
                    "px %d\n",
                    c.score, c.centroid_C.x(), c.centroid_C.y(), c.centroid_C.z(), c.height_m,
                    c.width_m, c.depth_extent_m, c.visible_m, c.shoulder_head_ratio, c.pixels);
      out += line;
    }
    return out.empty() ? "  (none)\n" : out;
  }

  model::StereoCalibration calib_;
  model::StereoRig rig_;
};

TEST_F(PersonDetectorTest, OnePersonAtTwoAndAHalfMetres) {
  // Given the floor (on the plain floor, which the matcher barely sees), and without it: on the
  // plain floor (no floor found: the visible height instead) and on a textured floor (found).
  sim::WorldConfig textured = make_world({2.5, 0.0, 1});
  textured.scene.floor.pattern = sim::SurfacePattern::kNoise;
  textured.scene.floor.accent_bgr = {70.0, 75.0, 80.0};
  textured.scene.floor.period_m = 0.1;
  const Shot plain_shot = shoot(make_world({2.5, 0.0, 1})), textured_shot = shoot(textured);
  const std::optional<PlaneC> true_floor = plain_shot.input.floor_C;
  for (const int mode : {0, 1, 2}) {
    const Shot& s = mode == 2 ? textured_shot : plain_shot;
    PersonInput in = s.input;
    if (mode != 0) in.floor_C.reset();
    PersonDetector detector;
    PersonMeasurement m;
    detector.process(in, m);
    SCOPED_TRACE(std::string(mode == 0   ? "given floor\n"
                             : mode == 1 ? "plain floor, not given\n"
                                         : "textured floor, not given\n") +
                 describe(m));
    ASSERT_FALSE(m.candidates.empty());
    EXPECT_EQ(m.floor_estimated, mode == 2);
    if (mode == 2) {
      ASSERT_TRUE(m.floor_C.has_value());
      EXPECT_GT(m.floor_C->normal_C.dot(true_floor->normal_C), std::cos(0.05));
      EXPECT_NEAR(true_floor->height_of(m.floor_C->point_C), 0.0, 0.05);
    }
    const PersonCandidate& best = m.candidates[0];
    EXPECT_LT((best.centroid_C - s.truth_C[0]).norm(), 0.3);
    RecordProperty("centroid_error_m_mode" + std::to_string(mode),
                   std::to_string((best.centroid_C - s.truth_C[0]).norm()));
    // Subject 1 is 1.86 m tall; without a floor the height is what the image shows of her.
    EXPECT_GT(best.height_m, mode == 1 ? 1.2 : 1.7);
    EXPECT_LT(best.height_m, 2.0);
    EXPECT_GT(best.score, 0.6);
    // Only one person-like region stands out.
    for (size_t k = 1; k < m.candidates.size(); ++k) {
      EXPECT_LT(m.candidates[k].score, 0.5) << "candidate " << k;
    }
    // The outputs line up: labels, depth, and the best mask's distance transform.
    ASSERT_EQ(m.labels.size(), s.disparity.size());
    ASSERT_EQ(m.best_distance.size(), s.disparity.size());
    EXPECT_EQ(m.labels.type(), CV_8U);
    EXPECT_EQ(m.depth.type(), CV_32F);
    EXPECT_EQ(m.best_distance.type(), CV_32F);
    EXPECT_EQ(cv::countNonZero(m.labels == 1), best.pixels);
    cv::Mat inside_distance;
    m.best_distance.copyTo(inside_distance, m.labels == 1);
    EXPECT_EQ(cv::countNonZero(inside_distance), 0) << "0 inside the mask";
    EXPECT_GT(m.best_distance.at<float>(5, 5), 10.0f) << "far from the person";
    // The status gate: the true torso is on the person, a point a metre aside is not, nor one
    // a metre behind.
    EXPECT_TRUE(on_person(m, 0, s.truth_C[0]));
    EXPECT_FALSE(on_person(m, 0, s.truth_C[0] + Eigen::Vector3d(1.0, 0.0, 0.0)));
    EXPECT_FALSE(on_person(m, 0, s.truth_C[0] + Eigen::Vector3d(0.0, 0.0, 1.0)));
    EXPECT_FALSE(on_person(m, 7, s.truth_C[0]));
  }
}

TEST_F(PersonDetectorTest, TwoPeopleTheNearerFirst) {
  const Person near{2.2, -0.6, 1, "procedural:reach"};
  const Person far{3.4, 0.7, 2, "procedural:reach"};
  sim::WorldConfig world = make_world(near);
  world.bystanders.push_back(bystander_of(far));
  Shot s = shoot(world, {make_world(far)});
  PersonDetector detector;
  PersonMeasurement m;
  detector.process(s.input, m);
  SCOPED_TRACE(describe(m));
  ASSERT_GE(m.candidates.size(), 2u);
  EXPECT_LT((m.candidates[0].centroid_C - s.truth_C[0]).norm(), 0.4) << "the nearer first";
  EXPECT_LT((m.candidates[1].centroid_C - s.truth_C[1]).norm(), 0.4);
  RecordProperty("near_error_m",
                 std::to_string((m.candidates[0].centroid_C - s.truth_C[0]).norm()));
  RecordProperty("far_error_m", std::to_string((m.candidates[1].centroid_C - s.truth_C[1]).norm()));
  EXPECT_GT(m.candidates[1].score, 0.5);
  for (size_t k = 2; k < m.candidates.size(); ++k) EXPECT_LT(m.candidates[k].score, 0.5);
}

TEST_F(PersonDetectorTest, EmptyRoomHasNoConvincingCandidate) {
  for (const std::string scene : {"plain", "cluttered", "table"}) {
    // The person stands 4 m to the side, far out of the ~60 degree view.
    Shot s = shoot(make_world({2.5, 4.0, 1}, scene));
    for (const bool known_floor : {true, false}) {
      PersonInput in = s.input;
      if (!known_floor) in.floor_C.reset();
      PersonDetector detector;
      PersonMeasurement m;
      detector.process(in, m);
      SCOPED_TRACE(scene + (known_floor ? " given floor\n" : " estimated floor\n") + describe(m));
      for (const PersonCandidate& c : m.candidates) EXPECT_LT(c.score, 0.5);
      if (m.candidates.empty()) {
        EXPECT_TRUE(m.best_distance.empty());
      }
    }
  }
}

TEST_F(PersonDetectorTest, SkinColouredWallChangesNothing) {
  const sim::WorldConfig plain = make_world({2.5, 0.0, 1});
  sim::WorldConfig skin = plain;
  ASSERT_FALSE(skin.scene.objects.empty());
  skin.scene.objects[0].surface.bgr = skin.subject.skin_bgr;
  skin.scene.objects[0].surface.skin_like = true;
  Shot a = shoot(plain), b = shoot(skin);
  ASSERT_GT(cv::norm(a.frame.left, b.frame.left, cv::NORM_L1) / a.frame.left.total(), 10.0)
      << "the walls differ in colour";
  PersonDetector detector;
  PersonMeasurement ma, mb;
  detector.process(a.input, ma);
  detector.process(b.input, mb);
  SCOPED_TRACE("plain\n" + describe(ma) + "skin\n" + describe(mb));
  ASSERT_FALSE(ma.candidates.empty());
  ASSERT_EQ(ma.candidates.size(), mb.candidates.size());
  EXPECT_LT((mb.candidates[0].centroid_C - b.truth_C[0]).norm(), 0.3);
  RecordProperty("skin_wall_error_m",
                 std::to_string((mb.candidates[0].centroid_C - b.truth_C[0]).norm()));
  EXPECT_LT((ma.candidates[0].centroid_C - mb.candidates[0].centroid_C).norm(), 0.1);
  EXPECT_NEAR(ma.candidates[0].score, mb.candidates[0].score, 0.15);
}

TEST_F(PersonDetectorTest, PersonOneMetreBeforeATexturedWallIsSeparated) {
  sim::WorldConfig world = make_world({2.5, 0.0, 1});
  ASSERT_FALSE(world.scene.objects.empty());
  // A high-texture wall, so that the matcher sees all of it, 1 m behind the person.
  sim::SceneObjectConfig& wall = world.scene.objects[0];
  wall.centre[2] = 1.0;
  wall.surface.pattern = sim::SurfacePattern::kNoise;
  wall.surface.accent_bgr = {60.0, 70.0, 80.0};
  wall.surface.period_m = 0.15;
  Shot s = shoot(world);
  PersonDetector detector;
  PersonMeasurement m;
  detector.process(s.input, m);
  SCOPED_TRACE(describe(m));
  ASSERT_FALSE(m.candidates.empty());
  const PersonCandidate& best = m.candidates[0];
  // On the person, not the wall: placed where the person stands (x, z). Before this wall the
  // person can break at the hips into an upper body and legs (person.continuity_m_per_m 0.02,
  // which the benchmark's dev and test splits prefer to 0.04), so the best candidate may be
  // either part, and its height says nothing.
  const Eigen::Vector2d off(best.centroid_C.x() - s.truth_C[0].x(),
                            best.centroid_C.z() - s.truth_C[0].z());
  EXPECT_LT(off.norm(), 0.3);
  RecordProperty("centroid_error_m", std::to_string((best.centroid_C - s.truth_C[0]).norm()));
  EXPECT_LT(best.depth_extent_m, 0.6) << "the wall is not part of the person";
  EXPECT_LT(best.width_m, 1.0);
  // The wall's pixels, a metre behind, are not the person's.
  const int wall_px = cv::countNonZero(m.depth > static_cast<float>(s.truth_C[0].z() + 0.7));
  EXPECT_GT(wall_px, 5000) << "the textured wall is matched";
  cv::Mat on_wall = (m.labels == 1) & (m.depth > static_cast<float>(s.truth_C[0].z() + 0.7));
  EXPECT_LT(cv::countNonZero(on_wall), best.pixels / 20);
}

TEST_F(PersonDetectorTest, DeterministicAndRejectsBadInput) {
  Shot s = shoot(make_world({2.5, 0.0, 1}));
  s.input.floor_C.reset();
  PersonDetector a, b;
  PersonMeasurement ma, mb;
  a.process(s.input, ma);
  a.process(s.input, ma);  // the second frame on warm buffers
  b.process(s.input, mb);
  ASSERT_EQ(ma.candidates.size(), mb.candidates.size());
  EXPECT_EQ(cv::norm(ma.labels, mb.labels, cv::NORM_INF), 0.0);
  for (size_t k = 0; k < ma.candidates.size(); ++k) {
    EXPECT_EQ(ma.candidates[k].score, mb.candidates[k].score);
  }
  PersonInput bad = s.input;
  bad.disparity = cv::Mat(240, 320, CV_32F, cv::Scalar(0));
  EXPECT_THROW(a.process(bad, ma), std::invalid_argument);
  bad = s.input;
  bad.fx_baseline = 0.0;
  EXPECT_THROW(a.process(bad, ma), std::invalid_argument);
  PersonDetectorConfig config;
  config.min_width_m = 2.0;
  EXPECT_THROW(PersonDetector{config}, config::ConfigError);
}

}  // namespace
}  // namespace hmc::cues

namespace hmc::cues {
namespace {

// Capsules on the person's true segments with radii like the body model's; `shift` moves the
// whole body (C, m) and `lower_left_arm` lets the left arm hang straight down instead.
SegmentAxes truth_axes(const sim::Points& p, const Eigen::Vector3d& shift, bool lower_left_arm) {
  SegmentAxes axes;
  const auto set = [&](int s, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
    axes[s].a_C = a + shift;
    axes[s].b_C = b + shift;
    axes[s].x_a = axes[s].x_b = axes[s].r_a = axes[s].r_b = r;
    axes[s].active = true;
  };
  set(model::kTorsoSeg, p[sim::kPTorso], p[sim::kPNeck], 0.15);
  set(model::kHeadSeg, p[sim::kPHeadBase], p[sim::kPHeadTop], 0.09);
  set(model::kUpperArmR, p[sim::kPShoulderR], p[sim::kPElbowR], 0.05);
  set(model::kForearmR, p[sim::kPElbowR], p[sim::kPWristR], 0.04);
  set(model::kHandR, p[sim::kPWristR], p[sim::kPHandTipR], 0.04);
  Eigen::Vector3d elbow = p[sim::kPElbowL], wrist = p[sim::kPWristL], tip = p[sim::kPHandTipL];
  if (lower_left_arm) {  // C's y points down
    elbow = p[sim::kPShoulderL] + Eigen::Vector3d(0.0, 0.3, 0.0);
    wrist = elbow + Eigen::Vector3d(0.0, 0.25, 0.0);
    tip = wrist + Eigen::Vector3d(0.0, 0.15, 0.0);
  }
  set(model::kUpperArmL, p[sim::kPShoulderL], elbow, 0.05);
  set(model::kForearmL, elbow, wrist, 0.04);
  set(model::kHandL, wrist, tip, 0.04);
  return axes;
}

// The silhouette term (silhouette.h) on a rendered person: small on the true body, growing with
// a shift, and the region -> model direction paying for a raised arm the model leaves down.
TEST_F(PersonDetectorTest, SilhouetteIsSmallOnTheBodyAndGrowsAwayFromIt) {
  sim::WorldConfig world = make_world({2.2, 0.0, 1, "procedural:exercise"});
  // The moment the left wrist is farthest aside of the pelvis: an arm reaching out (the block
  // matcher sees that textured sleeve; the other, bare arm it barely matches).
  sim::SyntheticWorld sw(world, calib_, kConfigDir / "skeletons");
  sim::MotionFrame f;
  double t_reach = 0.0, widest = -1.0;
  for (double t = 0.25; t < 6.0; t += 0.25) {
    sw.points(t, f);
    const double aside = std::abs(f.points[sim::kPWristL].x() - f.points[sim::kPTorso].x());
    if (aside > widest) widest = aside, t_reach = t;
  }
  ASSERT_GT(widest, 0.4) << "no reach in the motion";
  const Shot s = shoot(world, {}, t_reach);
  PersonDetector detector;
  PersonMeasurement m;
  detector.process(s.input, m);
  ASSERT_FALSE(m.candidates.empty()) << describe(m);
  SilhouetteConfig config;
  Silhouette sil;
  silhouette_samples(m, config, sil);
  ASSERT_TRUE(sil.valid);
  ASSERT_GT(sil.samples.size(), 20u);
  EXPECT_LE(static_cast<int>(sil.samples.size()), config.max_samples);
  for (const SilhouetteSample& q : sil.samples) {
    // In the region (its holes filled) and above the hips: no sample on the legs.
    EXPECT_EQ(m.best_distance.at<float>(static_cast<int>(q.v), static_cast<int>(q.u)), 0.0f);
    EXPECT_LT(q.v, m.candidates[0].box.y + 0.65 * m.candidates[0].box.height);
  }
  const auto score = [&](const Eigen::Vector3d& shift, bool lowered, bool both) {
    const std::optional<float> d =
        silhouette_score(truth_axes(s.points_C, shift, lowered), sil, both, config.truncate_m);
    EXPECT_TRUE(d.has_value());
    return d.value_or(-1.0f);
  };
  // Not 0: the person's bare right arm, reaching out, barely matches, so its capsules cost.
  const float on_body = score(Eigen::Vector3d::Zero(), false, true);
  EXPECT_LT(on_body, 0.05f);
  float last = on_body;
  for (const double dx : {0.1, 0.2, 0.3}) {  // upwards: C y points down
    const float d = score(Eigen::Vector3d(0.0, -dx, 0.0), false, true);
    EXPECT_GT(d, last + 0.005f) << "shifted " << dx << " m";
    last = d;
  }
  // The model arm hanging down lies on the torso's region: only the way back sees the raised arm.
  const float lowered_both = score(Eigen::Vector3d::Zero(), true, true);
  const float lowered_one = score(Eigen::Vector3d::Zero(), true, false);
  const float on_body_one = score(Eigen::Vector3d::Zero(), false, false);
  EXPECT_GT(lowered_both, on_body + 0.01f);
  EXPECT_LT(lowered_one - on_body_one, lowered_both - on_body);
  // Another candidate's samples lie on its own label (no holes filled: it has no distance
  // transform); an index past the candidates gives nothing.
  PersonMeasurement two = m;
  two.labels = m.labels.clone();
  cv::Mat mine = m.labels == m.candidates[0].label;
  two.labels.setTo(9, mine);
  two.candidates.push_back(m.candidates[0]);
  two.candidates.back().label = 9;
  Silhouette second;
  silhouette_samples(two, config, second, 1);
  ASSERT_TRUE(second.valid);
  ASSERT_GT(second.samples.size(), 20u);
  for (const SilhouetteSample& q : second.samples) {
    EXPECT_EQ(two.labels.at<uint8_t>(static_cast<int>(q.v), static_cast<int>(q.u)), 9);
  }
  silhouette_samples(two, config, second, 2);
  EXPECT_FALSE(second.valid);
  // A score of nothing: no region.
  PersonMeasurement empty;
  Silhouette none;
  silhouette_samples(empty, config, none);
  EXPECT_FALSE(none.valid);
  EXPECT_FALSE(silhouette_score(truth_axes(s.points_C, Eigen::Vector3d::Zero(), false), none, true,
                                config.truncate_m)
                   .has_value());
}

}  // namespace
}  // namespace hmc::cues
