// Skeleton maps, placement and resampling, procedural motions, and every shared BVH file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "drivers/recording/recorder.h"
#include "drivers/recording/replay_source.h"
#include "sim/world/motion.h"
#include "sim/world/procedural.h"

namespace hmc::sim {
namespace {

namespace fs = std::filesystem;

fs::path skeleton_dir() { return fs::path(HMC_SOURCE_DIR) / "config/skeletons"; }

fs::path data_dir() {
  const char* env = std::getenv("HMC_DATA_DIR");
  return env != nullptr ? fs::path(env) : fs::path(HMC_DEFAULT_DATA_DIR);
}

std::vector<fs::path> motion_files() {
  std::vector<fs::path> files;
  const fs::path dir = data_dir() / "motions";
  if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().extension() == ".bvh") files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Bones {
  double upper_arm_l, forearm_l, upper_arm_r, forearm_r, hips;  // clavicles move: no shoulders
};
Bones bones(const Points& p) {
  return {(p[kPShoulderL] - p[kPElbowL]).norm(), (p[kPElbowL] - p[kPWristL]).norm(),
          (p[kPShoulderR] - p[kPElbowR]).norm(), (p[kPElbowR] - p[kPWristR]).norm(),
          (p[kPHipL] - p[kPHipR]).norm()};
}

// Largest deviation of each bone from its length in the first sample, m.
double bone_drift(const std::vector<Points>& frames) {
  const Bones b0 = bones(frames.front());
  double worst = 0.0;
  for (const Points& p : frames) {
    const Bones b = bones(p);
    worst =
        std::max({worst, std::abs(b.upper_arm_l - b0.upper_arm_l),
                  std::abs(b.forearm_l - b0.forearm_l), std::abs(b.upper_arm_r - b0.upper_arm_r),
                  std::abs(b.forearm_r - b0.forearm_r), std::abs(b.hips - b0.hips)});
  }
  return worst;
}

class World : public ::testing::Test {
 protected:
  void SetUp() override { maps_ = load_skeleton_maps(skeleton_dir()); }
  std::vector<SkeletonMap> maps_;
};

TEST_F(World, SkeletonMapsLoadStrictly) {
  ASSERT_GE(maps_.size(), 3u);
  EXPECT_NO_THROW(find_skeleton_map("bandai_namco", maps_));
  EXPECT_NO_THROW(find_skeleton_map("cmu_iclone", maps_));
  EXPECT_NO_THROW(find_skeleton_map("procedural", maps_));
  try {
    find_skeleton_map("mixamo", maps_);
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bandai_namco"), std::string::npos) << e.what();
  }
  // A misspelt key is an error naming it.
  std::string text = read_text(skeleton_dir() / "procedural.yaml");
  text.replace(text.find("wrist_l:"), 8, "wirst_l:");
  try {
    config::load_string<SkeletonMap>(text, "procedural.yaml");
    FAIL() << "expected a throw";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("wirst_l"), std::string::npos) << e.what();
  }
}

TEST_F(World, MapIsPickedFromJointNamesNotFileNames) {
  const Bvh chain = load_bvh(fs::path(HMC_SOURCE_DIR) / "tests/sim/data/chain.bvh");
  try {
    pick_skeleton_map(chain, maps_);
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("hips, spine, leg"), std::string::npos) << what;
    EXPECT_NE(what.find("cmu_iclone"), std::string::npos) << what;
  }
  // The procedural skeleton under a misleading source name still gets its own map.
  const Bvh proc = parse_bvh(make_procedural_motion("wave", 1.0).to_text(), "cmu_002_06.bvh");
  EXPECT_EQ(pick_skeleton_map(proc, maps_).name, "procedural");
}

TEST_F(World, ResolvedMapAveragesJointsAndAddsLocalOffsets) {
  const Bvh chain = load_bvh(fs::path(HMC_SOURCE_DIR) / "tests/sim/data/chain.bvh");
  SkeletonMap m = find_skeleton_map("procedural", maps_);
  for (auto& p : m.points) p = JointRef{{"hips"}, {0, 0, 0}};
  m.points[kPTorso] = JointRef{{"spine", "leg"}, {0, 0, 0}};
  m.points[kPHead] = JointRef{{"spine"}, {0.0, 0.05, 0.0}};  // the spine's end site
  const ResolvedMap r(m, chain);
  std::vector<Eigen::Isometry3d> T;
  chain.forward_kinematics(1, 0.01, T);
  Points p;
  r.evaluate(T, p);
  // From the chain fixture's frame 1 (see world_bvh_test): spine (-0.09, 1.02, 0.03), leg
  // (0.01, 1.12, 0.03), spine end site (-0.09, 1.02, 0.08).
  EXPECT_LT((p[kPTorso] - Eigen::Vector3d(-0.04, 1.07, 0.03)).norm(), 1e-9);
  EXPECT_LT((p[kPHead] - Eigen::Vector3d(-0.09, 1.02, 0.08)).norm(), 1e-9);
  m.points[kPWristL] = JointRef{{"hand"}, {0, 0, 0}};
  try {
    ResolvedMap bad(m, chain);
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'hand'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("wrist_l"), std::string::npos) << e.what();
  }
}

TEST_F(World, ProceduralRestPoseHasTheDocumentedGeometry) {
  // exercise at t = 0 is the rest pose: shoulders 18 cm either side of the midline and 53 cm
  // above the pelvis centre (hips at 90 cm, shoulders at 143 cm), upper arm 29 cm. At heading
  // 0 the person's left is +x in W and up is -y.
  const Bvh b = make_procedural_motion("exercise", 6.0, 30.0);
  EXPECT_EQ(b.frame_count(), 181);
  const Motion m(b, pick_skeleton_map(b, maps_));
  EXPECT_EQ(m.map_name(), "procedural");
  MotionFrame f;
  m.sample(0.0, f);
  const Eigen::Vector3d d = f.points[kPShoulderL] - f.points[kPTorso];
  EXPECT_LT((d - Eigen::Vector3d(0.18, -0.53, 0.0)).norm(), 1e-9) << d.transpose();
  EXPECT_NEAR((f.points[kPShoulderL] - f.points[kPElbowL]).norm(), 0.29, 1e-9);
  EXPECT_NEAR((f.points[kPElbowR] - f.points[kPWristR]).norm(), 0.26, 1e-9);
  // At t = 1.5 s the lateral raise peaks: clavicle Rz(10), upper arm Rz(158) on top, so the
  // elbow is Rz(168) (0, -29, 0) cm = (29 sin 168, -29 cos 168, 0) cm from the shoulder in F.
  m.sample(1.5, f);
  const double a = 168.0 * M_PI / 180.0;
  const Eigen::Vector3d elbow_F(0.29 * std::sin(a), -0.29 * std::cos(a), 0.0);
  const Eigen::Vector3d elbow_W(elbow_F.x(), -elbow_F.y(), -elbow_F.z());
  EXPECT_LT((f.points[kPElbowL] - f.points[kPShoulderL] - elbow_W).norm(), 1e-9);
  EXPECT_LT(f.points[kPWristL].y(), f.points[kPShoulderL].y() - 0.4);  // hands overhead
  EXPECT_LT(f.points[kPWristR].y(), f.points[kPShoulderR].y() - 0.4);
}

TEST_F(World, OpenMotionTakesAFileOrAProceduralName) {
  const Motion wave = open_motion("wave", skeleton_dir(), {}, "", 3.0);
  EXPECT_EQ(wave.map_name(), "procedural");
  EXPECT_DOUBLE_EQ(wave.duration_s(), 3.0);
  EXPECT_GE(wave.find_joint("hmc_clavicle_l"), 0);
  EXPECT_THROW(open_motion("no_such_motion", skeleton_dir()), std::invalid_argument);
  EXPECT_THROW(open_motion("missing.BVH", skeleton_dir()), std::runtime_error);
  // Naming a map that does not fit the file fails naming the missing joint.
  try {
    open_motion("wave", skeleton_dir(), {}, "cmu_iclone", 1.0);
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("CC_Base_"), std::string::npos) << e.what();
  }
}

TEST_F(World, EveryProceduralMotionMovesPlausibly) {
  for (const std::string& name : procedural_motion_names()) {
    SCOPED_TRACE(name);
    const Bvh b = make_procedural_motion(name, 10.0);
    const Motion m(b, pick_skeleton_map(b, maps_));
    EXPECT_NEAR(m.natural_height_m(), 1.76, 0.03);
    std::vector<Points> frames;
    MotionFrame f;
    double x_min = 1e9, x_max = -1e9;
    for (int k = 0; k < m.frame_count_at(25.0); ++k) {
      m.sample(k / 25.0, f);
      frames.push_back(f.points);
      x_min = std::min(x_min, f.points[kPTorso].x());
      x_max = std::max(x_max, f.points[kPTorso].x());
      // Head above the pelvis, both feet below it.
      EXPECT_LT(f.points[kPHead].y(), f.points[kPTorso].y() - 0.6);
      EXPECT_GT(f.points[kPAnkleL].y(), f.points[kPTorso].y() + 0.6);
    }
    EXPECT_EQ(frames.size(), 251u);
    EXPECT_LT(bone_drift(frames), 1e-9);
    if (name == "steps") {
      EXPECT_GT(x_max - x_min, 0.4);  // +-25 cm side steps
    } else if (name == "crossing") {
      EXPECT_GT(x_max - x_min, 1.9);  // +-1 m across the room
    } else {
      EXPECT_LT(x_max - x_min, 0.05);
    }
    if (name == "wave") {
      // After the first second the right forearm stands up from the elbow.
      for (std::size_t k = 40; k < frames.size(); ++k) {
        EXPECT_LT(frames[k][kPWristR].y(), frames[k][kPElbowR].y() - 0.1) << k;
      }
    }
  }
  EXPECT_THROW(make_procedural_motion("moonwalk"), std::invalid_argument);
  EXPECT_THROW(make_procedural_motion("wave", 0.0), std::invalid_argument);
}

TEST_F(World, PlacementDistanceHeadingAndScale) {
  const Bvh b = make_procedural_motion("reach", 8.0);
  const SkeletonMap& map = pick_skeleton_map(b, maps_);
  for (const double heading : {0.0, M_PI / 2, -0.6}) {
    SCOPED_TRACE(heading);
    PlacementConfig pc;
    pc.distance_m = 3.2;
    pc.lateral_m = 0.4;
    pc.heading_rad = heading;
    pc.camera_height_m = 1.1;
    const Motion m(b, map, pc);
    MotionFrame f;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    const int n = m.frame_count_at(30.0);
    double lowest = -1e9;
    for (int k = 0; k < n; ++k) {
      m.sample(k / 30.0, f);
      mean += f.points[kPTorso];
      for (int p : {kPAnkleL, kPAnkleR, kPToeL, kPToeR}) lowest = std::max(lowest, f.points[p].y());
    }
    mean /= n;
    EXPECT_NEAR(mean.x(), 0.4, 1e-3);
    EXPECT_NEAR(mean.z(), 3.2, 1e-3);
    EXPECT_NEAR(lowest + 0.04, 1.1, 1e-9);  // the lowest foot joint sits 4 cm above the floor
    // Facing Ry(heading) (0, 0, -1): the nose is 12 cm in front of the head's base joint.
    m.sample(0.0, f);
    const Eigen::Vector3d forward(-std::sin(heading), 0.0, -std::cos(heading));
    const Eigen::Vector3d to_nose = f.points[kPNose] - f.points[kPHeadBase];
    EXPECT_NEAR(to_nose.dot(forward), 0.12, 1e-9);
    // The person's left is up x forward, with up = -y.
    const Eigen::Vector3d left = Eigen::Vector3d(0, -1, 0).cross(forward);
    EXPECT_NEAR((f.points[kPShoulderL] - f.points[kPShoulderR]).dot(left), 0.36, 1e-9);
  }
  // Scaling to a 1.50 m subject shrinks every length by 1.50 / 1.76.
  PlacementConfig small;
  small.subject_height_m = 1.50;
  const Motion m(b, map, small);
  EXPECT_NEAR(m.scale(), 1.50 / m.natural_height_m(), 1e-12);
  MotionFrame f;
  m.sample(0.0, f);
  EXPECT_NEAR((f.points[kPShoulderL] - f.points[kPElbowL]).norm(), 0.29 * m.scale(), 1e-9);
  EXPECT_NEAR((f.T_W_joint[m.find_joint("hmc_hand_l")].translation() -
               f.end_site_W[m.find_joint("hmc_hand_l")])
                  .norm(),
              0.18 * m.scale(), 1e-9);
}

TEST_F(World, ResamplingHitsSourceFramesAndPingPongs) {
  // 60 fps source, 30 fps output: output frame k is source frame 2k exactly.
  const Bvh b = make_procedural_motion("wave", 2.0, 60.0);
  const SkeletonMap& map = pick_skeleton_map(b, maps_);
  const Motion m(b, map);
  const std::vector<Points> raw = bvh_points(b, map);
  ASSERT_EQ(raw.size(), 121u);
  EXPECT_DOUBLE_EQ(m.duration_s(), 2.0);
  EXPECT_EQ(m.frame_count_at(30.0), 61);
  MotionFrame f;
  for (int k = 0; k < 61; k += 7) {
    m.sample(k / 30.0, f);
    for (int p = 0; p < kPointCount; ++p) {
      const Eigen::Vector3d want = m.T_W_F() * (m.scale() * raw[2 * k][p]);
      EXPECT_LT((f.points[p] - want).norm(), 1e-9) << k << " " << kPointNames[p];
    }
  }
  // Between two source frames a point lies within the distance it moves between them.
  m.sample(0.75 / 60.0 + 1.0, f);
  const Eigen::Vector3d a = m.T_W_F() * raw[60][kPWristR], c = m.T_W_F() * raw[61][kPWristR];
  EXPECT_LE((f.points[kPWristR] - a).norm(), (c - a).norm() + 1e-9);
  EXPECT_LE((f.points[kPWristR] - c).norm(), (c - a).norm() + 1e-9);
  // Past the end the clip plays backwards: t = 2 + 0.5 s shows the frame of t = 1.5 s.
  MotionFrame g;
  m.sample(2.5, f);
  m.sample(1.5, g);
  for (int p = 0; p < kPointCount; ++p) EXPECT_LT((f.points[p] - g.points[p]).norm(), 1e-9);
  // The scored joints are the first points.
  const auto joints = f.scored_joints();
  for (int j = 0; j < model::kJointCount; ++j) EXPECT_EQ(joints[j], f.points[j]);
}

// Standing height in W: the floor (camera_height_m below W's origin) to the highest head top
// over every source frame (sampled at clip time k / fps, less the motion's start offset).
double stature_m(const Motion& m, double camera_height_m, double start_s = 0.0) {
  MotionFrame f;
  double top = 1e9;
  for (int k = 0; k < m.source_frame_count(); ++k) {
    m.sample(k * m.source_frame_time_s() - start_s, f);
    top = std::min(top, f.points[kPHeadTop].y());
  }
  return camera_height_m - top;
}

TEST_F(World, SegmentScalesLengthenOnlyTheirBonesAndKeepTheStature) {
  const Bvh b = make_procedural_motion("exercise", 4.0);
  const SkeletonMap& map = pick_skeleton_map(b, maps_);
  PlacementConfig pc;
  pc.subject_height_m = 1.62;
  const Motion base(b, map, pc);
  pc.segments.upper_arm = 1.2;
  const Motion longer(b, map, pc);
  // Arms hang below the head top: the stature scale is unchanged, so lengths compare directly.
  EXPECT_NEAR(longer.scale(), base.scale(), 1e-12);
  MotionFrame f0, f1;
  for (const double t : {0.0, 0.8, 1.5}) {
    base.sample(t, f0);
    longer.sample(t, f1);
    const Bones b0 = bones(f0.points), b1 = bones(f1.points);
    EXPECT_NEAR(b1.upper_arm_l, 1.2 * b0.upper_arm_l, 1e-9) << t;
    EXPECT_NEAR(b1.upper_arm_r, 1.2 * b0.upper_arm_r, 1e-9) << t;
    EXPECT_NEAR(b1.forearm_l, b0.forearm_l, 1e-9) << t;
    EXPECT_NEAR(b1.forearm_r, b0.forearm_r, 1e-9) << t;
    EXPECT_NEAR(b1.hips, b0.hips, 1e-9) << t;
    EXPECT_NEAR((f1.points[kPShoulderL] - f1.points[kPShoulderR]).norm(),
                (f0.points[kPShoulderL] - f0.points[kPShoulderR]).norm(), 1e-9);
    EXPECT_NEAR((f1.points[kPHandTipL] - f1.points[kPWristL]).norm(),
                (f0.points[kPHandTipL] - f0.points[kPWristL]).norm(), 1e-9);
    // The BVH joint frames agree with the points.
    const int elbow = longer.find_joint("hmc_forearm_l");
    EXPECT_LT((f1.T_W_joint[elbow].translation() - f1.points[kPElbowL]).norm(), 1e-9);
  }
  // Every segment at once: each named length changes by its factor relative to the torso's
  // own scale, the standing height is still the subject's, and bones stay rigid over time.
  PlacementConfig all;
  all.subject_height_m = 1.62;
  all.segments.torso = 1.15;
  all.segments.neck = 1.3;
  all.segments.shoulder_breadth = 1.25;
  all.segments.upper_arm = 0.9;
  all.segments.forearm = 1.1;
  all.segments.hand = 1.4;
  all.segments.leg = 0.8;
  const Motion m(b, map, all);
  EXPECT_NEAR(stature_m(m, all.camera_height_m), 1.62, 1e-9);
  EXPECT_NEAR(stature_m(base, pc.camera_height_m), 1.62, 1e-9);
  base.sample(0.0, f0);
  m.sample(0.0, f1);
  const double k = m.scale() / base.scale();  // the uniform part between the two
  auto ratio = [&](Point a, Point c) {
    return (f1.points[a] - f1.points[c]).norm() / (k * (f0.points[a] - f0.points[c]).norm());
  };
  EXPECT_NEAR(ratio(kPWaist, kPChest), 1.15, 1e-9);
  EXPECT_NEAR(ratio(kPNeck, kPHeadBase), 1.3, 1e-9);
  EXPECT_NEAR(ratio(kPNeck, kPChest), 1.0, 1e-9);  // the upper chest moves rigidly
  EXPECT_NEAR(ratio(kPShoulderL, kPShoulderR), 1.25, 1e-9);
  // Wider, not higher: the clavicles keep their height above the chest joint (-y is up).
  EXPECT_NEAR((f1.points[kPClavicleL] - f1.points[kPChest]).y() /
                  (k * (f0.points[kPClavicleL] - f0.points[kPChest]).y()),
              1.0, 1e-9);
  EXPECT_NEAR(ratio(kPShoulderL, kPElbowL), 0.9, 1e-9);
  EXPECT_NEAR(ratio(kPElbowR, kPWristR), 1.1, 1e-9);
  EXPECT_NEAR(ratio(kPWristL, kPHandTipL), 1.4, 1e-9);
  EXPECT_NEAR(ratio(kPHipL, kPKneeL), 0.8, 1e-9);
  EXPECT_NEAR(ratio(kPKneeR, kPAnkleR), 0.8, 1e-9);
  EXPECT_NEAR(ratio(kPHipL, kPHipR), 1.0, 1e-9);
  EXPECT_NEAR(ratio(kPHeadBase, kPHeadTop), 1.0, 1e-9);  // head size is the renderer's
  std::vector<Points> frames;
  for (int i = 0; i < m.frame_count_at(10.0); ++i) {
    m.sample(i / 10.0, f1);
    frames.push_back(f1.points);
  }
  EXPECT_LT(bone_drift(frames), 1e-9);
  // A scale out of range is refused by name.
  try {
    config::load_string<PlacementConfig>("segments: {leg: 2.5}\n", "placement.yaml");
    FAIL() << "expected a throw";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("segments.leg"), std::string::npos) << e.what();
  }
  const PlacementConfig read = config::load_string<PlacementConfig>(
      "mirror: true\nstart_s: 2.5\nsegments: {upper_arm: 1.2, shoulder_breadth: 0.9}\n", "p.yaml");
  EXPECT_TRUE(read.mirror);
  EXPECT_EQ(read.start_s, 2.5);
  EXPECT_EQ(read.segments.upper_arm, 1.2);
  EXPECT_EQ(read.segments.shoulder_breadth, 0.9);
  EXPECT_EQ(read.segments.forearm, 1.0);
}

TEST_F(World, MirrorSwapsTheSidesAndKeepsTheBones) {
  const Bvh b = make_procedural_motion("wave", 4.0);  // the right hand waves
  const SkeletonMap& map = pick_skeleton_map(b, maps_);
  PlacementConfig pc;
  pc.lateral_m = 0.3;
  pc.heading_rad = 0.4;
  pc.subject_height_m = 1.7;
  const Motion plain(b, map, pc);
  pc.mirror = true;
  const Motion mirrored(b, map, pc);
  // The person's sagittal plane in W: through the mean pelvis (lateral, -, distance), its
  // normal the person's left.
  const Eigen::Vector3d forward(-std::sin(pc.heading_rad), 0.0, -std::cos(pc.heading_rad));
  const Eigen::Vector3d left = Eigen::Vector3d(0, -1, 0).cross(forward);
  const Eigen::Vector3d c(pc.lateral_m, 0.0, pc.distance_m);
  auto reflect = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return p - 2.0 * (p - c).dot(left) * left;
  };
  auto other = [](int p) {
    for (const auto& [l, r] : {std::pair{kPShoulderL, kPShoulderR}, std::pair{kPElbowL, kPElbowR},
                               std::pair{kPWristL, kPWristR}, std::pair{kPClavicleL, kPClavicleR},
                               std::pair{kPHandTipL, kPHandTipR}, std::pair{kPThumbL, kPThumbR},
                               std::pair{kPHipL, kPHipR}, std::pair{kPKneeL, kPKneeR},
                               std::pair{kPAnkleL, kPAnkleR}, std::pair{kPToeL, kPToeR}}) {
      if (p == l) return static_cast<int>(r);
      if (p == r) return static_cast<int>(l);
    }
    return p;
  };
  MotionFrame f0, f1;
  std::vector<Points> frames;
  for (const double t : {0.0, 1.2, 2.1, 3.3}) {
    SCOPED_TRACE(t);
    plain.sample(t, f0);
    mirrored.sample(t, f1);
    frames.push_back(f1.points);
    for (int p = 0; p < kPointCount; ++p) {
      EXPECT_LT((f1.points[p] - reflect(f0.points[other(p)])).norm(), 1e-9) << kPointNames[p];
    }
    // Left is still the person's left; the waving hand is the left one now.
    EXPECT_GT((f1.points[kPShoulderL] - f1.points[kPShoulderR]).dot(left), 0.3);
    EXPECT_GT((f1.points[kPHipL] - f1.points[kPHipR]).dot(left), 0.1);
    EXPECT_GT((f1.points[kPNose] - f1.points[kPHeadBase]).dot(forward), 0.05);  // still facing
    const Bones b0 = bones(f0.points), b1 = bones(f1.points);
    EXPECT_NEAR(b1.upper_arm_l, b0.upper_arm_r, 1e-9);
    EXPECT_NEAR(b1.forearm_r, b0.forearm_l, 1e-9);
    // The BVH joints are the file's joints reflected: the file's right hand is the left wrist.
    const int hand_r = mirrored.find_joint("hmc_hand_r");
    EXPECT_LT((f1.T_W_joint[hand_r].translation() - f1.points[kPWristL]).norm(), 1e-9);
    EXPECT_LT((f1.end_site_W[hand_r] - reflect(f0.end_site_W[hand_r])).norm(), 1e-9);
    EXPECT_NEAR(f1.T_W_joint[hand_r].linear().determinant(), -1.0, 1e-9);
    for (std::size_t j = 0; j < mirrored.joints().size(); ++j) {
      const int parent = mirrored.joints()[j].parent;
      if (parent < 0) continue;
      EXPECT_NEAR((f1.T_W_joint[j].translation() - f1.T_W_joint[parent].translation()).norm(),
                  (f0.T_W_joint[j].translation() - f0.T_W_joint[parent].translation()).norm(),
                  1e-9);
    }
  }
  EXPECT_LT(bone_drift(frames), 1e-9);
  // After the first second the unmirrored right forearm stands up; mirrored, the left one.
  plain.sample(2.1, f0);
  mirrored.sample(2.1, f1);
  EXPECT_LT(f0.points[kPWristR].y(), f0.points[kPElbowR].y() - 0.1);
  EXPECT_LT(f1.points[kPWristL].y(), f1.points[kPElbowL].y() - 0.1);
  EXPECT_GT(f1.points[kPWristR].y(), f1.points[kPElbowR].y() + 0.1);
}

TEST_F(World, StartOffsetShiftsTheClip) {
  const Bvh b = make_procedural_motion("reach", 4.0);
  const SkeletonMap& map = pick_skeleton_map(b, maps_);
  PlacementConfig pc;
  const Motion plain(b, map, pc);
  pc.start_s = 0.7;
  const Motion shifted(b, map, pc);
  MotionFrame f0, f1;
  double moved = 0;
  // 3.8 + 0.7 lies past the 4 s end: the ping-pong shows 3.5 s.
  for (const auto& [t, shown] : {std::pair{0.0, 0.7}, std::pair{1.25, 1.95}, std::pair{3.8, 3.5}}) {
    SCOPED_TRACE(t);
    shifted.sample(t, f1);
    plain.sample(shown, f0);
    EXPECT_EQ(f1.t_s, t);
    for (int p = 0; p < kPointCount; ++p) EXPECT_LT((f1.points[p] - f0.points[p]).norm(), 1e-9);
    plain.sample(t, f0);
    for (int p = 0; p < kPointCount; ++p)
      moved = std::max(moved, (f1.points[p] - f0.points[p]).norm());
  }
  EXPECT_GT(moved, 0.05) << "the offset shows other poses";
  // Placement comes from the whole clip, whatever the offset.
  EXPECT_LT((shifted.T_W_F().matrix() - plain.T_W_F().matrix()).norm(), 1e-12);
}

// The shared files' skeletons (twist bones, fingers, face joints): segment scales and mirroring
// keep every bone rigid, lengthen what they name, and keep the stature.
TEST_F(World, SegmentScalesAndMirrorOnSharedSkeletons) {
  std::vector<fs::path> picked;
  for (const fs::path& f : motion_files()) {
    const std::string name = f.filename().string();
    const bool cmu = name.rfind("cmu_", 0) == 0, bn = name.rfind("bn_", 0) == 0;
    const bool have_cmu = std::any_of(picked.begin(), picked.end(), [](const fs::path& p) {
      return p.filename().string().rfind("cmu_", 0) == 0;
    });
    const bool have_bn = std::any_of(picked.begin(), picked.end(), [](const fs::path& p) {
      return p.filename().string().rfind("bn_", 0) == 0;
    });
    if ((cmu && !have_cmu) || (bn && !have_bn)) picked.push_back(f);
  }
  if (picked.empty()) GTEST_SKIP() << "no shared motion files in " << (data_dir() / "motions");
  for (const fs::path& file : picked) {
    SCOPED_TRACE(file.filename().string());
    const Bvh b = load_bvh(file);
    const SkeletonMap& map = pick_skeleton_map(b, maps_);
    PlacementConfig pc;
    pc.subject_height_m = 1.1;  // a child
    const Motion base(b, map, pc);
    pc.mirror = true;
    pc.start_s = 0.5;
    pc.segments.torso = 0.9;
    pc.segments.neck = 0.8;
    pc.segments.shoulder_breadth = 0.85;
    pc.segments.upper_arm = 1.2;
    pc.segments.hand = 0.8;
    pc.segments.leg = 0.75;
    const Motion m(b, map, pc);
    EXPECT_NEAR(stature_m(m, pc.camera_height_m, pc.start_s), 1.1, 1e-9);
    MotionFrame f0, f1, first;
    m.sample(0.0, first);
    std::vector<Points> frames;
    double left_on_plus_x = 0;
    const int n = std::min(m.frame_count_at(5.0), 40);
    for (int k = 0; k < n; ++k) {
      m.sample(k / 5.0, f1);
      frames.push_back(f1.points);
      left_on_plus_x += (f1.points[kPShoulderL] - f1.points[kPShoulderR]).x() / n;
      for (std::size_t j = 0; j < m.joints().size(); ++j) {
        const int parent = m.joints()[j].parent;
        if (parent < 0 || m.joints()[parent].parent < 0) continue;  // root-carried translations
        const double l0 =
            (first.T_W_joint[j].translation() - first.T_W_joint[parent].translation()).norm();
        const double l1 =
            (f1.T_W_joint[j].translation() - f1.T_W_joint[parent].translation()).norm();
        ASSERT_NEAR(l0, l1, 1e-6) << m.joints()[j].name;
      }
    }
    EXPECT_LT(bone_drift(frames), 1e-6);
    // Mirrored, the left upper arm is the file's right one; forearms only follow the stature.
    base.sample(0.5, f0);
    m.sample(0.0, f1);
    const double k = m.scale() / base.scale();
    const Bones b0 = bones(f0.points), b1 = bones(f1.points);
    EXPECT_NEAR(b1.upper_arm_l / (k * b0.upper_arm_r), 1.2, 1e-6);
    EXPECT_NEAR(b1.forearm_l / (k * b0.forearm_r), 1.0, 1e-6);
    EXPECT_NEAR(b1.forearm_r / (k * b0.forearm_l), 1.0, 1e-6);
    const double thigh0 = (f0.points[kPHipR] - f0.points[kPKneeR]).norm();
    const double thigh1 = (f1.points[kPHipL] - f1.points[kPKneeL]).norm();
    EXPECT_NEAR(thigh1 / (k * thigh0), 0.75, 1e-6);
    EXPECT_GT(left_on_plus_x, 0.05);  // facing the camera, the person's left is +x
  }
}

TEST_F(World, TruthFromAMotionReplaysThroughARecording) {
  const Motion m = open_motion("reach", skeleton_dir(), {}, "", 1.0);
  const fs::path dir =
      fs::temp_directory_path() / ("hmc_world_truth_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  model::StereoCalibration calib = model::default_stereo_calibration();
  calib.left.width = calib.right.width = 16;
  calib.left.height = calib.right.height = 12;
  std::vector<std::array<Eigen::Vector3d, model::kJointCount>> written;
  {
    drivers::Recorder rec(dir, calib);
    MotionFrame f;
    for (int k = 0; k < 4; ++k) {
      m.sample(k / 30.0, f);
      StereoFrame frame;
      frame.seq = k;
      frame.t_left_ns = frame.t_right_ns = k * 33'333'333;
      frame.left = cv::Mat(12, 16, CV_8UC3, cv::Scalar(k, 0, 0));
      frame.right = frame.left.clone();
      rec.write(frame);
      rec.write_truth(frame.seq, f.scored_joints());
      written.push_back(f.scored_joints());
    }
  }
  const drivers::ReplaySource replay(dir);
  ASSERT_EQ(replay.truth().size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(replay.truth()[k].seq, static_cast<uint64_t>(k));
    for (int j = 0; j < model::kJointCount; ++j)
      EXPECT_EQ(replay.truth()[k].joints_W[j], written[k][j]);
  }
  fs::remove_all(dir);
}

// Every motion file in the shared data: header frame counts, the right family, constant
// limbs, a plausible stature and a person standing upright and facing the camera.
TEST_F(World, SharedMotionFiles) {
  const std::vector<fs::path> files = motion_files();
  ASSERT_FALSE(files.empty()) << "no *.bvh in " << (data_dir() / "motions")
                              << "; set HMC_DATA_DIR to the shared data folder";
  const std::regex frames_re(R"(Frames:\s*(\d+))");
  const std::regex time_re(R"(Frame Time:\s*([0-9.eE+-]+))");
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.filename().string());
    const std::string text = read_text(file);
    std::smatch fm, tm;
    ASSERT_TRUE(std::regex_search(text, fm, frames_re));
    ASSERT_TRUE(std::regex_search(text, tm, time_re));
    const Bvh b = parse_bvh(text, file.string());
    EXPECT_EQ(b.frame_count(), std::stoi(fm[1].str()));
    EXPECT_DOUBLE_EQ(b.frame_time_s(), std::stod(tm[1].str()));

    const SkeletonMap& map = pick_skeleton_map(b, maps_);
    const bool cc_names = b.find("CC_Base_Hip") >= 0;
    EXPECT_EQ(map.name, cc_names ? "cmu_iclone" : "bandai_namco");

    const std::vector<Points> raw = bvh_points(b, map);
    EXPECT_EQ(static_cast<int>(raw.size()), b.frame_count() - map.skip_leading_frames);
    EXPECT_LT(bone_drift(raw), 1e-6);
    const Bones b0 = bones(raw.front());
    for (const double len : {b0.upper_arm_l, b0.upper_arm_r}) {
      EXPECT_GT(len, 0.20);
      EXPECT_LT(len, 0.40);
    }
    for (const double len : {b0.forearm_l, b0.forearm_r}) {
      EXPECT_GT(len, 0.18);
      EXPECT_LT(len, 0.35);
    }

    const Motion m(b, map);
    EXPECT_GT(m.natural_height_m(), 1.45);
    EXPECT_LT(m.natural_height_m(), 2.00);
    std::vector<Points> placed;
    MotionFrame f;
    double nose_ahead = 0.0, left_on_plus_x = 0.0, head_above = 0.0;
    // 7 fps falls between source frames (30 and 60 fps): interpolated poses.
    const int n = m.frame_count_at(7.0);
    for (int k = 0; k < n; ++k) {
      m.sample(k / 7.0, f);
      placed.push_back(f.points);
      head_above += f.points[kPTorso].y() - f.points[kPHead].y();  // -y is up
      nose_ahead += f.points[kPHeadBase].z() - f.points[kPNose].z();
      left_on_plus_x += f.points[kPShoulderL].x() - f.points[kPShoulderR].x();
      // The head centre lies between the skull base and the top of the head.
      const Eigen::Vector3d up_head = f.points[kPHeadTop] - f.points[kPHeadBase];
      const double along = (f.points[kPHead] - f.points[kPHeadBase]).dot(up_head.normalized());
      EXPECT_GT(along, 0.05);
      EXPECT_LT(along, up_head.norm() - 0.05);
    }
    EXPECT_GT(head_above / n, 0.45);      // upright on average (one clip bends over)
    EXPECT_LT(bone_drift(placed), 1e-6);  // resampled, still exact
    EXPECT_GT(nose_ahead / n, 0.03);      // facing the camera on average
    EXPECT_GT(left_on_plus_x / n, 0.10);
    // Every BVH joint keeps its distance to its parent, and the scored wrist is the hand joint.
    MotionFrame first;
    m.sample(0.0, first);
    m.sample(m.duration_s() * 0.61, f);
    for (std::size_t j = 0; j < m.joints().size(); ++j) {
      const int parent = m.joints()[j].parent;
      if (parent < 0 || m.joints()[parent].parent < 0) continue;  // root-carried translations
      const double l0 =
          (first.T_W_joint[j].translation() - first.T_W_joint[parent].translation()).norm();
      const double l1 = (f.T_W_joint[j].translation() - f.T_W_joint[parent].translation()).norm();
      EXPECT_NEAR(l0, l1, 1e-6) << m.joints()[j].name;
    }
    const int hand = m.find_joint(map.points[kPWristL].joints.front());
    ASSERT_GE(hand, 0);
    EXPECT_LT((f.T_W_joint[hand].translation() - f.points[kPWristL]).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace hmc::sim
