// Tests of the rendered synthetic world: the person's skin lies where the ground truth says,
// images are deterministic for a seed, distortion follows the rig calibration, the PTU moves
// the images, and bad input fails with clear messages; the light (brightness, colour
// temperature, flicker), a mis-calibrated right camera, procedural wall textures and
// bystanders do what they say. Procedural motions only; few frames.
#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/config.h"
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
  static const std::vector<SkeletonMap> maps = load_skeleton_maps(kConfigDir / "skeletons");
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

std::shared_ptr<const Scene> make_scene(const std::string& name, double distance_m) {
  return std::make_shared<const Scene>(load_scene_config(kConfigDir, name), name,
                                       stage_origin(0.0, distance_m, 1.3));
}

cv::Mat to_cv(const Eigen::Matrix3d& m) {
  cv::Mat out(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

// Projects points given in the left camera frame into camera `camera` (0 left, 1 right) with
// OpenCV's own model of the calibration: independent of the renderer's geometry code.
std::vector<cv::Point2d> project(const model::StereoCalibration& calib, int camera,
                                 const std::vector<Eigen::Vector3d>& p_left) {
  std::vector<cv::Point3d> object;
  for (const auto& p : p_left) object.emplace_back(p.x(), p.y(), p.z());
  cv::Vec3d rvec(0, 0, 0), tvec(0, 0, 0);
  if (camera == 1) {
    cv::Rodrigues(to_cv(calib.R), rvec);
    tvec = cv::Vec3d(calib.T.x(), calib.T.y(), calib.T.z());
  }
  const model::CameraCalibration& cam = camera == 0 ? calib.left : calib.right;
  std::vector<cv::Point2d> image;
  cv::projectPoints(object, rvec, tvec, to_cv(cam.K), cv::Mat(cam.D), image);
  return image;
}

SurfaceLabel label_at(const cv::Mat& labels, const cv::Point2d& p) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  if (u < 0 || v < 0 || u >= labels.cols || v >= labels.rows) return SurfaceLabel::kNone;
  return static_cast<SurfaceLabel>(labels.at<uint8_t>(v, u));
}

// Skin by colour alone (the classic YCrCb box), on the 3x3 median around p.
bool skin_coloured(const cv::Mat& bgr, const cv::Point2d& p) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  if (u < 1 || v < 1 || u + 1 >= bgr.cols || v + 1 >= bgr.rows) return false;
  cv::Mat patch;
  cv::medianBlur(bgr(cv::Rect(u - 1, v - 1, 3, 3)).clone(), patch, 3);
  cv::Mat ycrcb;
  cv::cvtColor(patch, ycrcb, cv::COLOR_BGR2YCrCb);
  const cv::Vec3b c = ycrcb.at<cv::Vec3b>(1, 1);
  return c[1] >= 133 && c[1] <= 180 && c[2] >= 77 && c[2] <= 127;
}

struct SkinScore {
  int frames = 0;
  int all_on_skin = 0;
  int colour_skin = 0;
  int colour_checks = 0;
};

SkinScore score_skin(int subject_id, const std::string& motion_name, double distance_m) {
  const SubjectConfig subject = load_subject(kConfigDir, subject_id);
  const Motion motion = make_motion(motion_name, subject, distance_m);
  const model::StereoCalibration calib = model::default_stereo_calibration();
  StereoRenderer renderer(calib, RenderConfig{}, subject, make_scene("plain", distance_m), 7);
  const PoseAt pose_at = pose_of(motion);
  StereoImages images;
  PointSet truth;
  SkinScore score;
  for (int i = 0; i < 6; ++i) {
    const double t = 0.55 * i;
    renderer.render(i, t, 0, 0, pose_at, images);
    pose_at(t, truth);
    // Without a PTU, W is the left camera frame.
    const std::vector<Eigen::Vector3d> joints{truth[kPHead], truth[kPWristL], truth[kPWristR]};
    bool all = true;
    for (int cam = 0; cam < 2; ++cam) {
      const auto px = project(calib, cam, joints);
      const cv::Mat& labels = cam == 0 ? images.left_labels : images.right_labels;
      const cv::Mat& image = cam == 0 ? images.left : images.right;
      for (const auto& p : px) {
        const bool skin = label_at(labels, p) == SurfaceLabel::kSkin;
        all = all && skin;
        if (skin) {
          ++score.colour_checks;
          score.colour_skin += skin_coloured(image, p) ? 1 : 0;
        }
      }
    }
    ++score.frames;
    score.all_on_skin += all ? 1 : 0;
  }
  return score;
}

TEST(Render, TruthHeadAndWristsFallOnSkinInBothImages) {
  for (const auto& [subject, motion] :
       {std::pair{1, "wave"}, std::pair{2, "exercise"}, std::pair{3, "reach"}}) {
    const SkinScore s = score_skin(subject, motion, 2.5);
    EXPECT_GE(s.all_on_skin, s.frames * 2 / 3) << "subject " << subject << " " << motion;
    // The skin pixels look like skin to a plain colour classifier, through all camera effects.
    EXPECT_GE(s.colour_skin, s.colour_checks * 9 / 10) << "subject " << subject;
  }
}

TEST(Render, SameSeedSameImagesAnyThreadCount) {
  const SubjectConfig subject = load_subject(kConfigDir, 2);
  const Motion motion = make_motion("wave", subject, 2.0);
  const model::StereoCalibration calib = model::default_stereo_calibration();
  auto run = [&](uint64_t seed, int threads) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    StereoRenderer renderer(calib, RenderConfig{}, subject, make_scene("plain", 2.0), seed);
    std::vector<cv::Mat> out;
    StereoImages images;
    for (int i = 0; i < 2; ++i) {
      renderer.render(i, 0.4 + 0.3 * i, 0, 0, pose_of(motion), images);
      out.push_back(images.left.clone());
      out.push_back(images.right.clone());
    }
    return out;
  };
  const auto a = run(11, 1), b = run(11, 2), c = run(12, 2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(cv::norm(a[i], b[i], cv::NORM_INF), 0.0) << "image " << i;
    // Another seed changes the noise (and only slightly).
    const double diff = cv::norm(a[i], c[i], cv::NORM_L1) / a[i].total() / 3;
    EXPECT_GT(diff, 0.3) << "image " << i;
    EXPECT_LT(diff, 30.0) << "image " << i;
  }
}

// Small marker squares near the image corners land where cv::projectPoints puts them with the
// rig's distortion, in both cameras.
TEST(Render, DistortionMatchesRigCalibration) {
  const model::StereoCalibration calib = model::default_stereo_calibration();
  SceneConfig config;
  config.ceiling_height_m = 0;
  SceneObjectConfig wall;
  wall.centre = {0, 1.3, 1.0};
  wall.size = {20, 20, 0};
  wall.surface.bgr = {90, 90, 90};
  config.objects.push_back(wall);
  // Stage origin 2 m ahead on the floor 1.3 m below: the camera's optical axis is height 1.3.
  const Eigen::Vector3d origin = stage_origin(0, 2.0, 1.3);
  std::vector<Eigen::Vector3d> centres_W;
  for (const double x : {-1.35, 0.0, 1.35}) {
    for (const double h : {0.35, 1.3, 2.25}) {
      SceneObjectConfig marker;
      marker.centre = {x, h, 0.95};
      marker.size = {0.05, 0.05, 0};
      marker.surface.bgr = {250, 250, 250};
      marker.surface.skin_like = true;  // its own label, to find it
      config.objects.push_back(marker);
      centres_W.push_back(origin + Eigen::Vector3d(x, -h, 0.95));
    }
  }
  auto scene = std::make_shared<const Scene>(config, "markers", origin);
  RenderConfig render;
  render.effects.read_noise = 0;
  render.effects.shot_noise = 0;
  const SubjectConfig subject;
  StereoRenderer renderer(calib, render, subject, scene, 1);
  // Nobody in the room: every point behind the camera.
  const PoseAt nobody = [](double, PointSet& out) { out.fill(Eigen::Vector3d(0, 0, -10)); };
  StereoImages images;
  renderer.render(0, 0, 0, 0, nobody, images);
  if (std::getenv("HMC_RENDER_TEST_DUMP")) {
    cv::imwrite("/tmp/markers_left.png", images.left);
    cv::imwrite("/tmp/markers_labels.png", images.left_labels * 60);
  }
  double worst_pinhole = 0;
  for (int cam = 0; cam < 2; ++cam) {
    const cv::Mat& labels = cam == 0 ? images.left_labels : images.right_labels;
    const auto expected = project(calib, cam, centres_W);
    for (std::size_t m = 0; m < expected.size(); ++m) {
      const cv::Point2d e = expected[m];
      const cv::Rect window(static_cast<int>(e.x) - 12, static_cast<int>(e.y) - 12, 25, 25);
      ASSERT_TRUE((window & cv::Rect(0, 0, labels.cols, labels.rows)) == window)
          << "marker " << m << " projects outside camera " << cam;
      // Label pixels find the marker; its intensity-weighted centroid measures it. Rendering
      // samples pixel centres without antialiasing, so each edge may sit 0.5 px off.
      const cv::Mat& image = cam == 0 ? images.left : images.right;
      cv::Mat grey;
      cv::cvtColor(image(window), grey, cv::COLOR_BGR2GRAY);
      double border = 0;
      for (int k = 0; k < window.width; ++k) {
        border += grey.at<uint8_t>(0, k) + grey.at<uint8_t>(window.height - 1, k);
      }
      border /= 2.0 * window.width;
      double su = 0, sv = 0, n = 0, w_sum = 0;
      for (int v = 0; v < window.height; ++v) {
        for (int u = 0; u < window.width; ++u) {
          const uint8_t l = labels.at<uint8_t>(window.y + v, window.x + u);
          if (l == static_cast<uint8_t>(SurfaceLabel::kSkinLikeObject)) n += 1;
          const double w = std::max(0.0, grey.at<uint8_t>(v, u) - border);
          su += w * (window.x + u);
          sv += w * (window.y + v);
          w_sum += w;
        }
      }
      su /= w_sum / n;
      sv /= w_sum / n;
      ASSERT_GT(n, 20) << "marker " << m << " not found in camera " << cam;
      EXPECT_NEAR(su / n, e.x, 0.5) << "marker " << m << " camera " << cam;
      EXPECT_NEAR(sv / n, e.y, 0.5) << "marker " << m << " camera " << cam;
      // Where a pinhole camera would have put it: the test would catch a missing distortion.
      std::vector<cv::Point2d> pinhole;
      model::StereoCalibration ideal = calib;
      ideal.left.D.assign(5, 0.0);
      ideal.right.D.assign(5, 0.0);
      pinhole = project(ideal, cam, {centres_W[m]});
      worst_pinhole = std::max(worst_pinhole, cv::norm(pinhole[0] - e));
    }
  }
  EXPECT_GT(worst_pinhole, 5.0);
}

TEST(Render, PanTiltMovesTheImages) {
  model::StereoCalibration calib = model::default_stereo_calibration();
  calib.ptu = model::PtuMount{};  // cameras on the pan and tilt axes; W is the base frame
  const SubjectConfig subject = load_subject(kConfigDir, 1);
  const Motion motion = make_motion("exercise", subject, 2.5);
  StereoRenderer renderer(calib, RenderConfig{}, subject, make_scene("plain", 2.5), 3);
  const PoseAt pose_at = pose_of(motion);
  PointSet truth;
  pose_at(0, truth);
  StereoImages still, panned;
  renderer.render(0, 0, 0, 0, pose_at, still);
  const double pan = 0.12, tilt = -0.05;
  renderer.render(0, 0, pan, tilt, pose_at, panned);
  // The head in the camera frame after the turn: T_W_cam = Ry(pan) Rx(tilt) (then the
  // rectification of the left camera, which W ignores for the unrectified camera: identity).
  const Eigen::Matrix3d R_W_cam = (Eigen::AngleAxisd(pan, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()))
                                      .toRotationMatrix();
  const Eigen::Vector3d head_cam = R_W_cam.transpose() * truth[kPHead];
  const auto before = project(calib, 0, {truth[kPHead]});
  const auto after = project(calib, 0, {head_cam});
  EXPECT_LT(after[0].x, before[0].x - 40) << "positive pan moves the person left in the image";
  EXPECT_EQ(label_at(still.left_labels, before[0]), SurfaceLabel::kSkin);
  EXPECT_EQ(label_at(panned.left_labels, after[0]), SurfaceLabel::kSkin);
  EXPECT_NE(label_at(panned.left_labels, before[0]), SurfaceLabel::kSkin);
}

TEST(Render, TableHidesTheLowerTorso) {
  const SubjectConfig subject = load_subject(kConfigDir, 3);
  const Motion motion = make_motion("wave", subject, 2.5);
  const model::StereoCalibration calib = model::default_stereo_calibration();
  StereoRenderer renderer(calib, RenderConfig{}, subject, make_scene("table", 2.5), 5);
  StereoImages images;
  PointSet truth;
  const PoseAt pose_at = pose_of(motion);
  renderer.render(0, 0.5, 0, 0, pose_at, images);
  pose_at(0.5, truth);
  for (int cam = 0; cam < 2; ++cam) {
    const auto px = project(calib, cam, {truth[kPTorso], truth[kPHead]});
    const cv::Mat& labels = cam == 0 ? images.left_labels : images.right_labels;
    EXPECT_EQ(label_at(labels, px[0]), SurfaceLabel::kSkinLikeObject) << "camera " << cam;
    EXPECT_EQ(label_at(labels, px[1]), SurfaceLabel::kSkin) << "camera " << cam;
  }
}

TEST(Render, MotionBlurFollowsImageMotion) {
  const SubjectConfig subject = load_subject(kConfigDir, 1);
  const Motion motion = make_motion("wave", subject, 1.5);
  const model::StereoCalibration calib = model::default_stereo_calibration();
  RenderConfig config;
  config.exposure_s = 0.03;
  StereoRenderer renderer(calib, config, subject, make_scene("plain", 1.5), 5);
  StereoImages images;
  PointSet a, b;
  const PoseAt pose_at = pose_of(motion);
  const PoseAt frozen = [&](double, PointSet& out) { pose_at(1.0, out); };
  renderer.render(0, 1.0, 0, 0, frozen, images);
  EXPECT_EQ(renderer.last_exposure_samples(), 1);
  // Pick the fastest instant of the wave among a few.
  int most = 1;
  for (double t = 0.2; t < 3.0; t += 0.4) {
    renderer.render(0, t, 0, 0, pose_at, images);
    most = std::max(most, renderer.last_exposure_samples());
  }
  EXPECT_GE(most, 3);
}

TEST(Render, CamerasDifferInExposureAndDriftSlowly) {
  const model::StereoCalibration calib = model::default_stereo_calibration();
  CameraEffectsConfig effects;
  const CameraEffects left(calib.left, 0, effects, 9), right(calib.right, 1, effects, 9);
  for (const double t : {0.0, 3.0, 11.0}) {
    const cv::Vec3f l = left.gains(t), r = right.gains(t);
    for (int c = 0; c < 3; ++c) {
      EXPECT_LT(r[c] / l[c], 1.0 + 2 * effects.white_balance_drift) << "t " << t;
      EXPECT_GT(l[c], 1.0 - effects.gain_drift - effects.white_balance_drift - 1e-6);
    }
  }
  // Mean over channels of the ratio is the exposure difference, up to the casts.
  double ratio = 0;
  for (int c = 0; c < 3; ++c) ratio += right.gains(0)[c] / left.gains(0)[c] / 3;
  EXPECT_NEAR(ratio, effects.right_exposure, 0.2);
  // Drift: slow (nearly equal a frame apart), but it does move over seconds.
  const cv::Vec3f g0 = left.gains(5.0), g1 = left.gains(5.0 + 1.0 / 30), g2 = left.gains(9.0);
  EXPECT_LT(cv::norm(g1 - g0), 0.005);
  EXPECT_GT(cv::norm(g2 - g0), 0.005);
}

TEST(Render, SubjectsDiffer) {
  const SubjectConfig s1 = load_subject(kConfigDir, 1), s2 = load_subject(kConfigDir, 2),
                      s3 = load_subject(kConfigDir, 3);
  EXPECT_GT(s1.height_m, s2.height_m);
  EXPECT_GT(s2.height_m, s3.height_m);
  EXPECT_NE(s1.build, s2.build);
  EXPECT_GT(s1.skin_bgr[2], s2.skin_bgr[2]);
  EXPECT_GT(s2.skin_bgr[2], s3.skin_bgr[2]);
  EXPECT_NE(s1.shirt.pattern, s2.shirt.pattern);
  EXPECT_NE(s2.shirt.pattern, s3.shirt.pattern);
}

// --- World and camera variety -------------------------------------------------------------

const PoseAt kNobody = [](double, PointSet& out) { out.fill(Eigen::Vector3d(0, 0, -10)); };

// Noise and drifts off, so that image statistics show only what a test changes.
RenderConfig quiet_render() {
  RenderConfig r;
  r.effects.read_noise = 0;
  r.effects.shot_noise = 0;
  r.effects.gain_drift = 0;
  r.effects.white_balance_drift = 0;
  return r;
}

// A wall filling the view `behind_m` behind the stage origin 2 m ahead.
std::shared_ptr<const Scene> wall_scene(const SurfaceConfig& surface, double behind_m = 0.5) {
  SceneConfig config;
  SceneObjectConfig wall;
  wall.centre = {0, 1.3, behind_m};
  wall.size = {20, 20, 0};
  wall.surface = surface;
  config.objects.push_back(wall);
  return std::make_shared<const Scene>(config, "wall", stage_origin(0, 2.0, 1.3));
}

SurfaceConfig grey_surface(double level) {
  SurfaceConfig s;
  s.bgr = {level, level, level};
  return s;
}

StereoImages render_once(const RenderConfig& render, std::shared_ptr<const Scene> scene,
                         double t_s = 0.0, uint64_t frame = 0) {
  StereoRenderer renderer(model::default_stereo_calibration(), render, SubjectConfig{},
                          std::move(scene), 4);
  StereoImages images;
  renderer.render(frame, t_s, 0, 0, kNobody, images);
  return images;
}

double grey_mean(const cv::Mat& bgr) {
  const cv::Scalar m = cv::mean(bgr);
  return (m[0] + m[1] + m[2]) / 3;
}

TEST(Render, BrightnessScalesTheImageBeforeSaturation) {
  const auto scene = wall_scene(grey_surface(60));
  RenderConfig render = quiet_render();
  const StereoImages normal = render_once(render, scene);
  render.effects.brightness = 2.0;
  const StereoImages bright = render_once(render, scene);
  render.effects.brightness = 0.5;
  const StereoImages dim = render_once(render, scene);
  for (int cam = 0; cam < 2; ++cam) {
    const double base = grey_mean(cam == 0 ? normal.left : normal.right);
    ASSERT_LT(2 * base, 200) << "the test wall must not saturate";
    EXPECT_NEAR(grey_mean(cam == 0 ? bright.left : bright.right) / base, 2.0, 0.03) << cam;
    EXPECT_NEAR(grey_mean(cam == 0 ? dim.left : dim.right) / base, 0.5, 0.02) << cam;
  }
}

double red_over_blue(const cv::Mat& bgr) {
  const cv::Scalar m = cv::mean(bgr);
  return m[2] / m[0];
}

TEST(Render, WarmLightCastsRedAndWhiteBalanceRemovesSomeOfIt) {
  const auto scene = wall_scene(grey_surface(100));
  RenderConfig render = quiet_render();
  const StereoImages neutral = render_once(render, scene);
  // At exactly 6500 K there is no cast, however weak the white balance.
  for (const double correction : {0.0, 1.0}) {
    RenderConfig same = render;
    same.effects.colour_temperature_k = 6500;
    same.effects.white_balance_correction = correction;
    const StereoImages images = render_once(same, scene);
    EXPECT_EQ(cv::norm(images.left, neutral.left, cv::NORM_INF), 0.0) << correction;
    EXPECT_EQ(cv::norm(images.right, neutral.right, cv::NORM_INF), 0.0) << correction;
  }
  render.effects.colour_temperature_k = 2700;  // a tungsten bulb
  const StereoImages awb = render_once(render, scene);
  render.effects.white_balance_correction = 0.0;
  const StereoImages raw = render_once(render, scene);
  render.effects.white_balance_correction = 1.0;
  const StereoImages perfect = render_once(render, scene);
  render.effects.white_balance_correction = 0.7;
  render.effects.colour_temperature_k = 10000;  // overcast sky
  const StereoImages cold = render_once(render, scene);
  const double r0 = red_over_blue(neutral.left);
  EXPECT_GT(red_over_blue(awb.left), 1.5 * r0);
  EXPECT_GT(red_over_blue(raw.left), 3.0 * red_over_blue(awb.left));
  EXPECT_NEAR(red_over_blue(perfect.left) / r0, 1.0, 0.02);
  EXPECT_LT(red_over_blue(cold.left), 0.9 * r0);
  // The cast keeps the brightness roughly (brightness is its own setting).
  EXPECT_NEAR(grey_mean(awb.left) / grey_mean(neutral.left), 1.0, 0.2);
  EXPECT_GT(red_over_blue(awb.right), 1.5 * red_over_blue(neutral.right));
}

TEST(Render, FlickerFollowsTheLampInBothCamerasAndStopsAtZeroAmplitude) {
  const model::StereoCalibration calib = model::default_stereo_calibration();
  const auto scene = wall_scene(grey_surface(90));
  RenderConfig render = quiet_render();
  render.effects.flicker_amplitude = 0.3;
  render.effects.flicker_hz = 100;
  // The renderer's own effects for seed 4 (render_once's): the flicker phase is the seed's.
  const CameraEffects left(calib.left, 0, render.effects, 4),
      right(calib.right, 1, render.effects, 4);
  double lo = 10, hi = 0;
  for (double t = 0; t < 0.02; t += 1e-4) {
    EXPECT_EQ(left.light_level(t), right.light_level(t)) << "one lamp for both cameras";
    EXPECT_NEAR(left.light_level(t + 0.01), left.light_level(t), 1e-9) << "100 Hz";
    lo = std::min(lo, left.light_level(t));
    hi = std::max(hi, left.light_level(t));
  }
  EXPECT_NEAR(lo, 0.7, 0.01);
  EXPECT_NEAR(hi, 1.3, 0.01);
  // Frames at 30 fps catch the 100 Hz lamp at different phases; the image follows the lamp.
  std::vector<double> level, mean_left, mean_right;
  for (int i = 0; i < 3; ++i) {
    const double t = i / 30.0;
    const StereoImages images = render_once(render, scene, t, i);
    level.push_back(left.light_level(t));
    mean_left.push_back(grey_mean(images.left));
    mean_right.push_back(grey_mean(images.right));
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (std::abs(level[i] - level[j]) < 0.05) continue;
      EXPECT_EQ(mean_left[i] > mean_left[j], level[i] > level[j]) << i << " " << j;
      EXPECT_EQ(mean_right[i] > mean_right[j], level[i] > level[j]) << i << " " << j;
      EXPECT_NEAR(mean_left[i] / mean_left[j], level[i] / level[j], 0.02) << i << " " << j;
    }
  }
  EXPECT_GT(
      *std::max_element(level.begin(), level.end()) - *std::min_element(level.begin(), level.end()),
      0.2);
  render.effects.flicker_amplitude = 0;
  const double steady = grey_mean(render_once(render, scene, 0, 0).left);
  for (int i = 1; i < 3; ++i) {
    EXPECT_EQ(grey_mean(render_once(render, scene, i / 30.0, i).left), steady) << i;
  }
}

// Centroid of the pixels labelled `label`.
cv::Point2d centroid_of(const cv::Mat& labels, SurfaceLabel label) {
  const cv::Moments m = cv::moments(labels == static_cast<uint8_t>(label), true);
  return m.m00 > 0 ? cv::Point2d(m.m10 / m.m00, m.m01 / m.m00) : cv::Point2d(-1, -1);
}

TEST(Render, RightCameraErrorMovesOnlyTheRightImage) {
  const model::StereoCalibration calib = model::default_stereo_calibration();
  SceneConfig config;
  SceneObjectConfig wall;
  wall.centre = {0, 1.3, 1.0};
  wall.size = {20, 20, 0};
  wall.surface.bgr = {90, 90, 90};
  config.objects.push_back(wall);
  SceneObjectConfig marker;  // on the optical axis, 2.95 m ahead
  marker.centre = {0, 1.3, 0.95};
  marker.size = {0.08, 0.08, 0};
  marker.surface.bgr = {250, 250, 250};
  marker.surface.skin_like = true;
  config.objects.push_back(marker);
  auto scene = std::make_shared<const Scene>(config, "marker", stage_origin(0, 2.0, 1.3));
  const StereoImages nominal = render_once(RenderConfig{}, scene);
  const cv::Point2d at = centroid_of(nominal.right_labels, SurfaceLabel::kSkinLikeObject);
  ASSERT_GT(at.x, 0);
  const double fx = calib.right.K(0, 0), depth = 2.95;

  RenderConfig turned;
  turned.right_camera_rotation_error_rad = {0, 0.01, 0};  // turned right: the scene moves left
  const StereoImages rotated = render_once(turned, scene);
  EXPECT_EQ(cv::norm(rotated.left, nominal.left, cv::NORM_INF), 0.0) << "left unchanged";
  const cv::Point2d r = centroid_of(rotated.right_labels, SurfaceLabel::kSkinLikeObject);
  EXPECT_NEAR(r.x - at.x, -fx * 0.01, 0.15 * fx * 0.01);
  EXPECT_NEAR(r.y - at.y, 0.0, 0.5);
  EXPECT_GT(cv::norm(rotated.right, nominal.right, cv::NORM_INF), 100.0) << "the marker moved";

  RenderConfig shifted;
  shifted.right_camera_translation_error_m = {0.02, 0, 0};  // 2 cm to its right
  const StereoImages moved = render_once(shifted, scene);
  EXPECT_EQ(cv::norm(moved.left, nominal.left, cv::NORM_INF), 0.0) << "left unchanged";
  const cv::Point2d m = centroid_of(moved.right_labels, SurfaceLabel::kSkinLikeObject);
  EXPECT_NEAR(m.x - at.x, -fx * 0.02 / depth, 0.2 * fx * 0.02 / depth);

  StereoRenderer renderer(calib, turned, SubjectConfig{}, scene, 4);
  const Eigen::Isometry3d T_right_rendered =
      renderer.T_W_camera(0, 0, 0).inverse() * renderer.T_W_camera(1, 0, 0);
  EXPECT_NEAR(
      Eigen::AngleAxisd((calib.T_left_right().linear().transpose() * T_right_rendered.linear()))
          .angle(),
      0.01, 1e-9);
}

// Mean squared Sobel gradient of the image's grey levels in its middle half.
double gradient_energy(const cv::Mat& bgr) {
  cv::Mat grey, dx, dy;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  const cv::Rect middle(bgr.cols / 4, bgr.rows / 4, bgr.cols / 2, bgr.rows / 2);
  cv::Sobel(grey(middle), dx, CV_32F, 1, 0);
  cv::Sobel(grey(middle), dy, CV_32F, 0, 1);
  return (cv::mean(dx.mul(dx))[0] + cv::mean(dy.mul(dy))[0]);
}

TEST(Render, BrickAndNoiseWallsAreDeterministicAndHighlyTextured) {
  SurfaceConfig surface;
  surface.bgr = {160, 170, 180};
  surface.accent_bgr = {80, 85, 90};
  const double plain = gradient_energy(render_once(RenderConfig{}, wall_scene(surface)).left);
  for (const auto& [pattern, period] :
       {std::pair{SurfacePattern::kBricks, 0.25}, std::pair{SurfacePattern::kNoise, 0.1}}) {
    surface.pattern = pattern;
    surface.period_m = period;
    const StereoImages a = render_once(RenderConfig{}, wall_scene(surface));
    const StereoImages b = render_once(RenderConfig{}, wall_scene(surface));
    EXPECT_EQ(cv::norm(a.left, b.left, cv::NORM_INF), 0.0) << static_cast<int>(pattern);
    EXPECT_EQ(cv::norm(a.right, b.right, cv::NORM_INF), 0.0) << static_cast<int>(pattern);
    const double energy = gradient_energy(a.left);
    EXPECT_GT(energy, 10 * plain) << static_cast<int>(pattern) << ": " << energy << " vs " << plain;
    // Both colours show: the wall spans most of bgr..accent_bgr.
    double lo = 0, hi = 0;
    cv::Mat grey;
    cv::cvtColor(a.left, grey, cv::COLOR_BGR2GRAY);
    cv::minMaxLoc(grey, &lo, &hi);
    EXPECT_GT(hi - lo, 50) << static_cast<int>(pattern);
  }
  // The names load from a scene file.
  const SceneConfig loaded = config::load_string<SceneConfig>(
      "objects:\n  - {surface: {pattern: bricks}}\n  - {surface: {pattern: noise}}\n");
  EXPECT_EQ(loaded.objects[0].surface.pattern, SurfacePattern::kBricks);
  EXPECT_EQ(loaded.objects[1].surface.pattern, SurfacePattern::kNoise);
}

Motion make_placed_motion(const std::string& name, const SubjectConfig& subject, double distance_m,
                          double lateral_m) {
  static const std::vector<SkeletonMap> maps = load_skeleton_maps(kConfigDir / "skeletons");
  PlacementConfig placement;
  placement.distance_m = distance_m;
  placement.lateral_m = lateral_m;
  placement.subject_height_m = subject.height_m;
  return Motion(make_procedural_motion(name, 4.0), find_skeleton_map("procedural", maps),
                placement);
}

bool is_body(uint8_t label) {
  return label >= static_cast<uint8_t>(SurfaceLabel::kSkin) &&
         label <= static_cast<uint8_t>(SurfaceLabel::kShoes);
}

cv::Mat body_mask(const cv::Mat& labels) {
  cv::Mat mask(labels.size(), CV_8U);
  for (int i = 0; i < static_cast<int>(labels.total()); ++i) {
    mask.data[i] = is_body(labels.data[i]) ? 255 : 0;
  }
  return mask;
}

// The main person (subject 1) alone, a bystander (subject 2 in a red shirt) alone, and both.
struct BystanderRender {
  StereoImages main_only, bystander_only, both;
  PointSet bystander_points;
};

BystanderRender render_bystander(double distance_m, double lateral_m) {
  const model::StereoCalibration calib = model::default_stereo_calibration();
  const SubjectConfig main_subject = load_subject(kConfigDir, 1);
  SubjectConfig other = load_subject(kConfigDir, 2);
  other.shirt.pattern = ClothPattern::kPlain;
  other.shirt.base_bgr = {40, 40, 210};
  const Motion main_motion = make_motion("wave", main_subject, 2.5);
  const Motion other_motion = make_placed_motion("exercise", other, distance_m, lateral_m);
  const auto scene = make_scene("plain", 2.5);
  const double t = 0.7;
  BystanderRender out;
  StereoRenderer alone(calib, RenderConfig{}, main_subject, scene, 6);
  alone.render(0, t, 0, 0, pose_of(main_motion), out.main_only);
  StereoRenderer other_alone(calib, RenderConfig{}, main_subject, scene, 6,
                             {{other, pose_of(other_motion)}});
  other_alone.render(0, t, 0, 0, kNobody, out.bystander_only);
  StereoRenderer both(calib, RenderConfig{}, main_subject, scene, 6,
                      {{other, pose_of(other_motion)}});
  both.render(0, t, 0, 0, pose_of(main_motion), out.both);
  pose_of(other_motion)(t, out.bystander_points);
  return out;
}

TEST(Render, BystanderAppearsInBothCameras) {
  const BystanderRender r = render_bystander(3.3, 1.0);
  if (std::getenv("HMC_RENDER_TEST_DUMP")) cv::imwrite("/tmp/bystander_left.png", r.both.left);
  const model::StereoCalibration calib = model::default_stereo_calibration();
  const auto head = [&](int cam) { return project(calib, cam, {r.bystander_points[kPHead]})[0]; };
  for (int cam = 0; cam < 2; ++cam) {
    const cv::Mat& alone = cam == 0 ? r.main_only.left_labels : r.main_only.right_labels;
    const cv::Mat& both = cam == 0 ? r.both.left_labels : r.both.right_labels;
    EXPECT_EQ(label_at(alone, head(cam)), SurfaceLabel::kScene) << "camera " << cam;
    EXPECT_TRUE(is_body(static_cast<uint8_t>(label_at(both, head(cam))))) << "camera " << cam;
    // Scene pixels that became a body: the bystander's (the main person did not move).
    int appeared = 0;
    for (int i = 0; i < static_cast<int>(alone.total()); ++i) {
      appeared +=
          alone.data[i] == static_cast<uint8_t>(SurfaceLabel::kScene) && is_body(both.data[i]);
    }
    EXPECT_GT(appeared, 2000) << "camera " << cam;
    // The main person is still all there.
    EXPECT_EQ(cv::countNonZero(body_mask(alone) & ~body_mask(both)), 0) << "camera " << cam;
  }
}

// Where both bodies cover a pixel, the nearer one shows: compared in the overlap's interior,
// away from the optics blur at its edges.
void expect_nearer_shows(const BystanderRender& r, bool main_in_front) {
  for (int cam = 0; cam < 2; ++cam) {
    const StereoImages& m = r.main_only;
    const StereoImages& b = r.bystander_only;
    const cv::Mat overlap = body_mask(cam == 0 ? m.left_labels : m.right_labels) &
                            body_mask(cam == 0 ? b.left_labels : b.right_labels);
    cv::Mat inside;
    cv::erode(overlap, inside, cv::Mat(), cv::Point(-1, -1), 3);
    ASSERT_GT(cv::countNonZero(inside), 300) << "the bodies must overlap, camera " << cam;
    const cv::Mat& both = cam == 0 ? r.both.left : r.both.right;
    const cv::Mat& front =
        main_in_front ? (cam == 0 ? m.left : m.right) : (cam == 0 ? b.left : b.right);
    const cv::Mat& back =
        main_in_front ? (cam == 0 ? b.left : b.right) : (cam == 0 ? m.left : m.right);
    cv::Mat diff_front, diff_back;
    cv::absdiff(both, front, diff_front);
    cv::absdiff(both, back, diff_back);
    const int n = cv::countNonZero(inside);
    const cv::Scalar f = cv::mean(diff_front, inside), k = cv::mean(diff_back, inside);
    EXPECT_LT(f[0] + f[1] + f[2], 1.0) << "camera " << cam << ", " << n << " px";
    EXPECT_GT(k[0] + k[1] + k[2], 30.0) << "camera " << cam;
    // Labels follow the nearer body too.
    const cv::Mat& both_labels = cam == 0 ? r.both.left_labels : r.both.right_labels;
    const cv::Mat& front_labels = main_in_front ? (cam == 0 ? m.left_labels : m.right_labels)
                                                : (cam == 0 ? b.left_labels : b.right_labels);
    cv::Mat differ = (both_labels != front_labels) & inside;
    EXPECT_EQ(cv::countNonZero(differ), 0) << "camera " << cam;
  }
}

TEST(Render, BystanderBehindIsHiddenByThePersonAndInFrontHidesThem) {
  expect_nearer_shows(render_bystander(3.6, 0.2), true);
  expect_nearer_shows(render_bystander(1.7, 0.15), false);
}

TEST(Render, AFastBystanderSetsTheExposureSamples) {
  const model::StereoCalibration calib = model::default_stereo_calibration();
  const SubjectConfig subject = load_subject(kConfigDir, 1);
  const Motion main_motion = make_motion("wave", subject, 2.5);
  const Motion other = make_placed_motion("wave", subject, 1.5, -0.6);
  RenderConfig config;
  config.exposure_s = 0.03;
  const PoseAt pose_at = pose_of(main_motion);
  const PoseAt frozen = [&](double, PointSet& out) { pose_at(1.0, out); };
  StereoRenderer alone(calib, config, subject, make_scene("plain", 2.5), 5);
  StereoRenderer with(calib, config, subject, make_scene("plain", 2.5), 5,
                      {{subject, pose_of(other)}});
  StereoImages images;
  int most = 1;
  for (double t = 0.2; t < 3.0; t += 0.4) {
    alone.render(0, t, 0, 0, frozen, images);
    EXPECT_EQ(alone.last_exposure_samples(), 1);
    with.render(0, t, 0, 0, frozen, images);
    most = std::max(most, with.last_exposure_samples());
  }
  EXPECT_GE(most, 3);
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Render, BadInputFailsClearly) {
  const std::string scene = message_of([] { load_scene_config(kConfigDir, "garden"); });
  EXPECT_NE(scene.find("unknown scene 'garden'"), std::string::npos) << scene;
  EXPECT_NE(scene.find("cluttered, plain, table"), std::string::npos) << scene;
  const std::string subject = message_of([] { load_subject(kConfigDir, 9); });
  EXPECT_NE(subject.find("unknown subject 9"), std::string::npos) << subject;
  EXPECT_NE(subject.find("1, 2, 3"), std::string::npos) << subject;

  const fs::path dir = fs::temp_directory_path() / "hmc_render_test_bad";
  fs::create_directories(dir / "subjects");
  fs::create_directories(dir / "scenes");
  std::ofstream(dir / "subjects" / "subject1.yaml") << "height_m: 1.8\nshirt: {patern: stripes}\n";
  const std::string key = message_of([&] { load_subject(dir, 1); });
  EXPECT_NE(key.find("shirt.patern"), std::string::npos) << key;
  std::ofstream(dir / "scenes" / "room.yaml")
      << "objects:\n  - {name: poster, surface: {pattern: photo, photo: no_such_photo.jpg}}\n";
  const SceneConfig room = load_scene_config(dir, "room");
  const std::string photo = message_of([&] { Scene(room, "room", stage_origin(0, 2, 1.3)); });
  EXPECT_NE(photo.find("no_such_photo.jpg"), std::string::npos) << photo;
  EXPECT_NE(photo.find("poster"), std::string::npos) << photo;
  std::ofstream(dir / "scenes" / "odd.yaml") << "ceiling_height_m: -1\n";
  const std::string range = message_of([&] { load_scene_config(dir, "odd"); });
  EXPECT_NE(range.find("ceiling_height_m"), std::string::npos) << range;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hmc::sim
