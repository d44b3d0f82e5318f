// Tests of the person's look for random worlds: head size, bald heads, glasses, an open
// jacket and a held object each show where and as they should, and with every new field at
// its default the images are those of a subject without them. Procedural motions; few frames.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "model/calibration.h"
#include "sim/render/renderer.h"
#include "sim/render/scene.h"
#include "sim/render/subject.h"
#include "sim/world/motion.h"
#include "sim/world/procedural.h"
#include "sim/world/skeleton_map.h"

namespace hmc::sim {
namespace {

namespace fs = std::filesystem;
const fs::path kConfigDir = fs::path(HMC_SOURCE_DIR) / "config";

Motion make_motion(const std::string& name, const SubjectConfig& subject, double distance_m) {
  const std::vector<SkeletonMap> maps = load_skeleton_maps(kConfigDir / "skeletons");
  PlacementConfig placement;
  placement.distance_m = distance_m;
  placement.subject_height_m = subject.height_m;
  return Motion(make_procedural_motion(name, 4.0), find_skeleton_map("procedural", maps),
                placement);
}

PoseAt pose_of(const Motion& motion) {
  auto frame = std::make_shared<MotionFrame>();
  return [&motion, frame](double t, PointSet& out) {
    motion.sample(t, *frame);
    out = frame->points;
  };
}

// Walls behind the person ("plain"), or nothing but the floor (void around the person, so
// every scene label above the horizon is a held object).
std::shared_ptr<const Scene> make_scene(bool walls, double distance_m) {
  const SceneConfig config = walls ? load_scene_config(kConfigDir, "plain") : SceneConfig{};
  return std::make_shared<const Scene>(config, walls ? "plain" : "empty",
                                       stage_origin(0.0, distance_m, 1.3));
}

// No noise and no motion blur: colours and labels depend on the look alone.
RenderConfig quiet() {
  RenderConfig config;
  config.exposure_s = 0.0;
  config.effects.read_noise = 0;
  config.effects.shot_noise = 0;
  return config;
}

StereoImages render(const SubjectConfig& subject, const Motion& motion, double t, bool walls,
                    double distance_m) {
  StereoRenderer renderer(model::default_stereo_calibration(), quiet(), subject,
                          make_scene(walls, distance_m), 3);
  StereoImages images;
  renderer.render(0, t, 0, 0, pose_of(motion), images);
  return images;
}

cv::Mat to_cv(const Eigen::Matrix3d& m) {
  cv::Mat out(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

// A W point (the left camera frame without a PTU) in the left image, with OpenCV's model.
cv::Point2d project_left(const Eigen::Vector3d& p) {
  const model::StereoCalibration calib = model::default_stereo_calibration();
  std::vector<cv::Point2d> image;
  cv::projectPoints(std::vector<cv::Point3d>{{p.x(), p.y(), p.z()}}, cv::Vec3d(0, 0, 0),
                    cv::Vec3d(0, 0, 0), to_cv(calib.left.K), cv::Mat(calib.left.D), image);
  return image[0];
}

SurfaceLabel label_at(const cv::Mat& labels, const cv::Point2d& p) {
  return static_cast<SurfaceLabel>(
      labels.at<uint8_t>(static_cast<int>(std::lround(p.y)), static_cast<int>(std::lround(p.x))));
}

// Mean BGR of the 3x3 pixels around p.
cv::Vec3d colour_at(const cv::Mat& bgr, const cv::Point2d& p) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  const cv::Scalar m = cv::mean(bgr(cv::Rect(u - 1, v - 1, 3, 3)));
  return {m[0], m[1], m[2]};
}

int count_label(const cv::Mat& labels, SurfaceLabel label, const cv::Rect& window) {
  const cv::Rect w = window & cv::Rect(0, 0, labels.cols, labels.rows);
  return cv::countNonZero(labels(w) == static_cast<int>(label));
}

cv::Rect window_around(const cv::Point2d& p, int half) {
  return {static_cast<int>(p.x) - half, static_cast<int>(p.y) - half, 2 * half + 1, 2 * half + 1};
}

PointSet points_at(const Motion& motion, double t) {
  PointSet p;
  pose_of(motion)(t, p);
  return p;
}

TEST(PersonLook, NewFieldsAtTheirDefaultsChangeNothing) {
  const SubjectConfig subject = load_subject(kConfigDir, 2);
  const Motion motion = make_motion("wave", subject, 2.0);
  // Colours and sizes of features that are switched off draw nothing.
  SubjectConfig off = subject;
  off.glasses_bgr = {200, 0, 0};
  off.jacket_bgr = {0, 200, 0};
  off.held_object.size = {0.3, 0.4, 0.3};
  off.held_object.bgr = {0, 0, 200};
  // A placement with every new field spelt out at its default is the same motion.
  const std::vector<SkeletonMap> maps = load_skeleton_maps(kConfigDir / "skeletons");
  const PlacementConfig spelt = config::load_string<PlacementConfig>(
      "distance_m: 2.0\nsubject_height_m: " + std::to_string(subject.height_m) +
          "\nmirror: false\nstart_s: 0\nsegments: {torso: 1, neck: 1, shoulder_breadth: 1, "
          "upper_arm: 1, forearm: 1, hand: 1, leg: 1}\n",
      "placement.yaml");
  const Motion same(make_procedural_motion("wave", 4.0), find_skeleton_map("procedural", maps),
                    spelt);
  for (const double t : {0.4, 1.7}) {
    const StereoImages a = render(subject, motion, t, true, 2.0);
    const StereoImages b = render(off, same, t, true, 2.0);
    EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0) << t;
    EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0) << t;
    EXPECT_EQ(cv::norm(a.left_labels, b.left_labels, cv::NORM_INF), 0.0) << t;
    // And one switched on does change the image (the comparison can fail).
    SubjectConfig on = off;
    on.jacket = true;
    const StereoImages c = render(on, same, t, true, 2.0);
    EXPECT_GT(cv::norm(a.left, c.left, cv::NORM_INF), 50.0) << t;
  }
  // Subject files without the new keys load with the defaults; children's heights load.
  const SubjectConfig child = config::load_string<SubjectConfig>(
      "height_m: 0.9\nhair: bald\nhead_scale: 1.3\nheld_object: {hand: left}\n", "child.yaml");
  EXPECT_EQ(child.height_m, 0.9);
  EXPECT_EQ(child.hair, HairStyle::kBald);
  EXPECT_EQ(child.held_object.hand, HeldHand::kLeft);
  EXPECT_FALSE(child.glasses);
  EXPECT_FALSE(child.jacket);
  EXPECT_THROW(config::load_string<SubjectConfig>("height_m: 0.85\n", "s.yaml"),
               config::ConfigError);
  EXPECT_THROW(config::load_string<SubjectConfig>("held_object: {hand: both}\n", "s.yaml"),
               config::ConfigError);
}

TEST(PersonLook, BaldHeadsShowSkinWhereShortHairShowsHair) {
  SubjectConfig subject = load_subject(kConfigDir, 1);
  ASSERT_EQ(subject.hair, HairStyle::kShort);
  const Motion motion = make_motion("exercise", subject, 1.6);
  const PointSet p = points_at(motion, 0.0);
  // 80 % of the way from the head centre to the head top: the crown.
  const cv::Point2d crown = project_left(p[kPHead] + 0.8 * (p[kPHeadTop] - p[kPHead]));
  const cv::Rect head = window_around(project_left(p[kPHead]), 60);
  const StereoImages hair = render(subject, motion, 0.0, true, 1.6);
  subject.hair = HairStyle::kBald;
  const StereoImages bald = render(subject, motion, 0.0, true, 1.6);
  EXPECT_EQ(label_at(hair.left_labels, crown), SurfaceLabel::kHair);
  EXPECT_EQ(label_at(bald.left_labels, crown), SurfaceLabel::kSkin);
  EXPECT_GT(count_label(hair.left_labels, SurfaceLabel::kHair, head), 300);
  EXPECT_EQ(count_label(bald.left_labels, SurfaceLabel::kHair, head), 0);
  EXPECT_GT(count_label(bald.left_labels, SurfaceLabel::kSkin, head),
            count_label(hair.left_labels, SurfaceLabel::kSkin, head) + 300);
}

TEST(PersonLook, HeadScaleGrowsTheHead) {
  SubjectConfig subject = load_subject(kConfigDir, 3);
  const Motion motion = make_motion("exercise", subject, 1.6);
  const PointSet p = points_at(motion, 0.0);
  const cv::Rect head = window_around(project_left(p[kPHead]), 90);
  auto head_pixels = [&](const StereoImages& im) {
    return count_label(im.left_labels, SurfaceLabel::kSkin, head) +
           count_label(im.left_labels, SurfaceLabel::kHair, head) +
           count_label(im.left_labels, SurfaceLabel::kFaceFeature, head);
  };
  const int adult = head_pixels(render(subject, motion, 0.0, true, 1.6));
  subject.head_scale = 1.4;
  const int child = head_pixels(render(subject, motion, 0.0, true, 1.6));
  // The area grows as 1.4^2 = 1.96; the neck in the window does not.
  EXPECT_GT(child, 1.6 * adult);
  EXPECT_LT(child, 2.1 * adult);
}

TEST(PersonLook, GlassesAddDarkFaceFeatures) {
  SubjectConfig subject = load_subject(kConfigDir, 2);
  const Motion motion = make_motion("exercise", subject, 1.6);
  const PointSet p = points_at(motion, 0.0);
  const cv::Rect head = window_around(project_left(p[kPHead]), 60);
  const StereoImages plain = render(subject, motion, 0.0, true, 1.6);
  subject.glasses = true;
  subject.glasses_bgr = {10, 10, 10};
  const StereoImages glasses = render(subject, motion, 0.0, true, 1.6);
  const int before = count_label(plain.left_labels, SurfaceLabel::kFaceFeature, head);
  const int after = count_label(glasses.left_labels, SurfaceLabel::kFaceFeature, head);
  EXPECT_GT(after, before + 40);
  // The new feature pixels are dark frames.
  const cv::Mat added = (glasses.left_labels == static_cast<int>(SurfaceLabel::kFaceFeature)) &
                        (plain.left_labels != static_cast<int>(SurfaceLabel::kFaceFeature));
  cv::Mat grey;
  cv::cvtColor(glasses.left, grey, cv::COLOR_BGR2GRAY);
  EXPECT_LT(cv::mean(grey, added)[0], 60.0);
  // Nothing of the glasses below the nose or beyond the head.
  cv::Mat outside = added.clone();
  outside(head & cv::Rect(0, 0, outside.cols, outside.rows)).setTo(0);
  EXPECT_EQ(cv::countNonZero(outside), 0);
}

TEST(PersonLook, JacketCoversArmsAndSidesButNotTheFrontStrip) {
  SubjectConfig subject = load_subject(kConfigDir, 2);
  subject.shirt.pattern = ClothPattern::kPlain;
  subject.shirt.base_bgr = {170, 60, 40};  // blue
  subject.shirt.sleeves = SleeveLength::kLong;
  const Motion motion = make_motion("exercise", subject, 2.0);
  const PointSet p = points_at(motion, 0.0);
  const Eigen::Vector3d left = (p[kPShoulderL] - p[kPShoulderR]).normalized();
  const Eigen::Vector3d chest = 0.5 * (p[kPChest] + 0.5 * (p[kPShoulderL] + p[kPShoulderR]));
  const cv::Point2d upper_arm = project_left(0.5 * (p[kPShoulderL] + p[kPElbowL]));
  const cv::Point2d cuff = project_left(p[kPElbowR] + 0.9 * (p[kPWristR] - p[kPElbowR]));
  const cv::Point2d strip = project_left(chest);
  const cv::Point2d side = project_left(chest + 0.09 * left);
  const StereoImages shirt = render(subject, motion, 0.0, true, 2.0);
  subject.jacket = true;
  subject.jacket_bgr = {40, 170, 40};  // green
  const StereoImages jacket = render(subject, motion, 0.0, true, 2.0);
  auto green = [](const cv::Vec3d& c) { return c[1] > c[0] + 40 && c[1] > c[2] + 40; };
  auto blue = [](const cv::Vec3d& c) { return c[0] > c[1] + 40 && c[0] > c[2] + 40; };
  for (const auto& [name, at] :
       {std::pair{"upper arm", upper_arm}, std::pair{"chest side", side}}) {
    EXPECT_TRUE(blue(colour_at(shirt.left, at))) << name << " " << colour_at(shirt.left, at);
    EXPECT_TRUE(green(colour_at(jacket.left, at))) << name << " " << colour_at(jacket.left, at);
    EXPECT_EQ(label_at(jacket.left_labels, at), SurfaceLabel::kCloth) << name;
  }
  // The shirt's cuff stops short of the wrist; the jacket's sleeve reaches it.
  EXPECT_EQ(label_at(shirt.left_labels, cuff), SurfaceLabel::kSkin);
  EXPECT_EQ(label_at(jacket.left_labels, cuff), SurfaceLabel::kCloth);
  EXPECT_TRUE(green(colour_at(jacket.left, cuff))) << colour_at(jacket.left, cuff);
  // Down the front the shirt shows through the open jacket.
  EXPECT_TRUE(blue(colour_at(jacket.left, strip))) << colour_at(jacket.left, strip);
  EXPECT_EQ(label_at(jacket.left_labels, strip), SurfaceLabel::kCloth);
  // Hands and face stay skin.
  EXPECT_EQ(label_at(jacket.left_labels, project_left(p[kPHead])), SurfaceLabel::kSkin);
}

TEST(PersonLook, HeldObjectIsSceneAtTheHandAndMovesWithIt) {
  SubjectConfig subject = load_subject(kConfigDir, 1);
  const Motion motion = make_motion("wave", subject, 1.8);  // the right hand waves
  const SubjectConfig empty_handed = subject;
  subject.held_object.hand = HeldHand::kRight;
  subject.held_object.bgr = {30, 30, 220};
  auto palm = [&](double t, bool right) {
    const PointSet p = points_at(motion, t);
    const int wrist = right ? kPWristR : kPWristL, tip = right ? kPHandTipR : kPHandTipL;
    return project_left(p[wrist] + 0.78 * (p[tip] - p[wrist]));
  };
  // The object's pixels: scene labels where the empty-handed render has none.
  auto object_centroid = [&](const SubjectConfig& s, double t, int& count) {
    const StereoImages with = render(s, motion, t, false, 1.8);
    const StereoImages without = render(empty_handed, motion, t, false, 1.8);
    const cv::Mat added = (with.left_labels == static_cast<int>(SurfaceLabel::kScene)) &
                          (without.left_labels != static_cast<int>(SurfaceLabel::kScene));
    count = cv::countNonZero(added);
    const cv::Moments m = cv::moments(added, true);
    // At the palm the object hides the hand.
    EXPECT_EQ(label_at(without.left_labels, palm(t, s.held_object.hand == HeldHand::kRight)),
              SurfaceLabel::kSkin);
    EXPECT_EQ(label_at(with.left_labels, palm(t, s.held_object.hand == HeldHand::kRight)),
              SurfaceLabel::kScene);
    return m.m00 > 0 ? cv::Point2d(m.m10 / m.m00, m.m01 / m.m00) : cv::Point2d(-1e3, -1e3);
  };
  int n1 = 0, n2 = 0;
  const double t1 = 1.6, t2 = 2.2;
  const cv::Point2d c1 = object_centroid(subject, t1, n1);
  const cv::Point2d c2 = object_centroid(subject, t2, n2);
  // 8 x 20 cm at 1.8 m: some 25 x 60 px, less what the arm hides.
  EXPECT_GT(n1, 400);
  EXPECT_GT(n2, 400);
  EXPECT_LT(cv::norm(c1 - palm(t1, true)), 15.0);
  EXPECT_LT(cv::norm(c2 - palm(t2, true)), 15.0);
  const cv::Point2d hand_moved = palm(t2, true) - palm(t1, true);
  ASSERT_GT(cv::norm(hand_moved), 15.0) << "pick instants where the hand moves";
  EXPECT_LT(cv::norm((c2 - c1) - hand_moved), 6.0);
  // In the other hand it is at the other hand.
  subject.held_object.hand = HeldHand::kLeft;
  // (The hanging hand is before the floor, also scene: only the pixels over the body count.)
  int n3 = 0;
  const cv::Point2d c3 = object_centroid(subject, t1, n3);
  EXPECT_GT(n3, 50);
  EXPECT_LT(cv::norm(c3 - palm(t1, false)), 30.0);
}

}  // namespace
}  // namespace hmc::sim
