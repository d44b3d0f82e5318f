#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "cues/edges/edge_cue.h"
#include "cues/skin/skin_blobs.h"
#include "cues/skin/skin_cue.h"
#include "cues/skin/skin_model.h"
#include "test_scene.h"

namespace hmc::cues {
namespace {

PreprocessedFrame frame_from(const cv::Mat& bgr) {
  PreprocessedFrame f;
  f.left = bgr.clone();
  f.right = bgr.clone();
  cv::cvtColor(f.left, f.grey_left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(f.right, f.grey_right, cv::COLOR_BGR2GRAY);
  return f;
}

TEST(EdgePrepare, DistanceImageIsTruncatedDistanceToNearestEdge) {
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar::all(40));
  cv::rectangle(img, cv::Rect(50, 30, 40, 50), cv::Scalar::all(200), cv::FILLED);
  EdgeConfig config;
  config.use_motion_mask = false;
  config.truncate_px = 15.0;
  EdgePrepare prepare(config);
  EdgeMeasurement m;
  prepare.process(frame_from(img), m);
  ASSERT_TRUE(m.valid);
  std::vector<cv::Point> edges;
  cv::findNonZero(m.edges, edges);
  ASSERT_GT(edges.size(), 100u) << "Canny must find the rectangle's outline";
  // Brute force: truncated Euclidean distance to the nearest edge pixel.
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> xs(0, img.cols - 1), ys(0, img.rows - 1);
  for (int k = 0; k < 200; ++k) {
    const int x = xs(rng), y = ys(rng);
    double best = std::numeric_limits<double>::max();
    for (const cv::Point& e : edges) best = std::min(best, std::hypot(e.x - x, e.y - y));
    EXPECT_NEAR(m.distance.at<float>(y, x), std::min(best, 15.0), 1e-3) << x << "," << y;
  }
}

TEST(EdgePrepare, MotionMaskKeepsOnlyMovingEdges) {
  cv::Mat a(120, 160, CV_8UC3, cv::Scalar::all(40));
  cv::rectangle(a, cv::Rect(10, 10, 30, 30), cv::Scalar::all(200), cv::FILLED);  // static
  cv::Mat b = a.clone();
  cv::rectangle(a, cv::Rect(90, 40, 30, 30), cv::Scalar::all(200), cv::FILLED);
  cv::rectangle(b, cv::Rect(100, 40, 30, 30), cv::Scalar::all(200), cv::FILLED);  // moved
  EdgeConfig config;
  config.motion.memory_s = 0.5;
  EdgePrepare prepare(config);
  EdgeMeasurement m;
  PreprocessedFrame fa = frame_from(a), fb = frame_from(b);
  fa.t_left_ns = 0;
  fb.t_left_ns = 1'000'000'000;
  prepare.process(fa, m);
  prepare.process(fb, m);
  EXPECT_EQ(cv::countNonZero(m.edges(cv::Rect(0, 0, 60, 60))), 0) << "static square kept";
  EXPECT_GT(cv::countNonZero(m.edges(cv::Rect(80, 30, 70, 50))), 50) << "moving square lost";
}

TEST(EdgeScore, IsTheMeanDistanceAtContourPoints) {
  EdgeMeasurement m;
  m.distance = cv::Mat(50, 50, CV_32F, cv::Scalar(0.0f));
  m.distance.at<float>(10, 20) = 4.0f;
  m.distance.at<float>(30, 5) = 2.0f;
  m.truncate_px = 20.0f;
  model::ModelView view;
  view.cameras[0].contour[0] = {20.2f, 9.8f};
  view.cameras[0].contour[1] = {5.0f, 30.0f};
  view.cameras[0].contour[2] = {-30.0f, 10.0f};  // outside: counts as the truncation
  view.cameras[0].contour_count = 3;
  EXPECT_FLOAT_EQ(edge_score(view, m), (4.0f + 2.0f + 20.0f) / 3.0f);
  view.cameras[0].contour_count = 0;
  EXPECT_FLOAT_EQ(edge_score(view, m), 20.0f);
}

TEST(EdgeConfig, ValidationNamesTheField) {
  try {
    config::load_string<EdgeConfig>("canny_low: 200\ncanny_high: 100\n", "ed.yaml");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("canny_low"), std::string::npos) << e.what();
  }
  EXPECT_THROW(config::load_string<EdgeConfig>("sigmaa: 3\n"), config::ConfigError);
}

std::filesystem::path default_skin_file() {
  return std::filesystem::path(HMC_SOURCE_DIR) / "config/skin/default.yaml";
}

TEST(SkinModel, ShippedModelSeparatesSkinFromOtherColours) {
  const SkinModel model = SkinModel::load(default_skin_file());
  // Skin tones across complexions (RGB), from light to dark.
  const std::vector<cv::Vec3i> skin_rgb{{224, 172, 140}, {198, 134, 66}, {141, 85, 36},
                                        {255, 219, 172}, {92, 56, 40},   {205, 135, 95}};
  const std::vector<cv::Vec3i> other_rgb{{40, 70, 150},   {60, 140, 60},  {128, 128, 128},
                                         {250, 250, 250}, {30, 160, 170}, {150, 60, 160},
                                         {10, 10, 10},    {230, 230, 40}};
  // The locus is a hard region, so bins on its rim hold the fraction inside; dark skin sits
  // near the rim, which is why the blob threshold is below one half.
  const float threshold = static_cast<float>(SkinBlobConfig{}.threshold);
  for (const auto& c : skin_rgb) {
    EXPECT_GT(model.probability(c[2], c[1], c[0]), threshold) << c;
  }
  for (const auto& c : other_rgb) {
    EXPECT_LT(model.probability(c[2], c[1], c[0]), 0.5f * threshold) << c;
  }
  // back_project agrees with probability() pixel by pixel.
  cv::Mat img(1, static_cast<int>(skin_rgb.size()), CV_8UC3);
  for (std::size_t i = 0; i < skin_rgb.size(); ++i) {
    img.at<cv::Vec3b>(0, static_cast<int>(i)) =
        cv::Vec3b(skin_rgb[i][2], skin_rgb[i][1], skin_rgb[i][0]);
  }
  cv::Mat prob;
  model.back_project(img, prob);
  for (int i = 0; i < img.cols; ++i) {
    const cv::Vec3b p = img.at<cv::Vec3b>(0, i);
    EXPECT_NEAR(prob.at<uint8_t>(0, i) / 255.0, model.probability(p[0], p[1], p[2]), 1.0 / 255);
  }
}

TEST(SkinModel, ShippedModelIsTheDocumentedSorianoLocus) {
  const SkinModel shipped = SkinModel::load(default_skin_file());
  const SkinModel locus = SkinModel::soriano_locus(shipped.file().bins, shipped.file().min_sum);
  ASSERT_EQ(shipped.file().histogram.size(), locus.file().histogram.size());
  for (std::size_t i = 0; i < locus.file().histogram.size(); ++i) {
    EXPECT_NEAR(shipped.file().histogram[i], locus.file().histogram[i], 1e-6) << "bin " << i;
  }
  // Spot-check the locus formula by hand at two chromaticities: (r, g) = (0.45, 0.31) lies
  // between g_down = 0.2715 and g_up = 0.3499 over the whole bin; (0.45, 0.40) is above g_up.
  const int bins = locus.file().bins;
  EXPECT_GT(
      locus.file().histogram[static_cast<int>(0.45 * bins) * bins + static_cast<int>(0.31 * bins)],
      0.9);
  EXPECT_EQ(
      locus.file().histogram[static_cast<int>(0.45 * bins) * bins + static_cast<int>(0.40 * bins)],
      0.0);
}

TEST(SkinModel, LearnerSeparatesMaskedColours) {
  cv::Mat img(60, 60, CV_8UC3, cv::Scalar(150, 80, 40));
  cv::Mat mask(60, 60, CV_8UC1, cv::Scalar(0));
  img(cv::Rect(10, 10, 20, 20)).setTo(cv::Scalar(70, 110, 190));
  mask(cv::Rect(10, 10, 20, 20)).setTo(255);
  SkinLearner learner(16, 30);
  learner.add(img, mask);
  EXPECT_EQ(learner.skin_pixels(), 400.0);
  const SkinModel model = learner.finish("test");
  EXPECT_GT(model.probability(70, 110, 190), 0.9f);
  EXPECT_LT(model.probability(150, 80, 40), 0.1f);
  // Round trip through the file format.
  const auto file = std::filesystem::temp_directory_path() / "hmc_cues_skin_roundtrip.yaml";
  model.save(file);
  const SkinModel again = SkinModel::load(file);
  EXPECT_EQ(again.file().histogram, model.file().histogram);
  std::filesystem::remove(file);
  SkinLearner empty;
  EXPECT_THROW(empty.finish("x"), std::runtime_error);
  EXPECT_THROW(learner.add(img, cv::Mat(10, 10, CV_8UC1)), std::invalid_argument);
}

TEST(SkinModel, MissingOrBadFileIsAClearError) {
  try {
    SkinModel::load("/nonexistent/skin.yaml");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/skin.yaml"), std::string::npos);
  }
  SkinModelFile f;
  f.bins = 4;
  f.histogram.assign(3, 0.5);
  EXPECT_THROW(SkinModel{f}, config::ConfigError);
}

TEST(SkinBlobDetector, MergesNearbySmallBlobsAndDropsSpecks) {
  cv::Mat prob(100, 100, CV_8UC1, cv::Scalar(0));
  cv::Mat bgr(100, 100, CV_8UC3, cv::Scalar(70, 110, 190));
  prob(cv::Rect(10, 10, 20, 20)).setTo(255);  // a face-sized blob
  prob(cv::Rect(60, 60, 6, 6)).setTo(255);    // two small halves of one hand...
  prob(cv::Rect(68, 60, 6, 6)).setTo(255);    // ...2 px apart
  prob.at<uint8_t>(90, 10) = 255;             // a speck
  SkinBlobConfig config;
  config.open_px = 0;
  SkinBlobDetector detector(config);
  cv::Mat mask;
  SkinBlobs blobs;
  detector.process(prob, bgr, mask, blobs);
  ASSERT_EQ(blobs.count, 2);
  EXPECT_FLOAT_EQ(blobs.blobs[0].area, 400.0f);
  EXPECT_NEAR(blobs.blobs[0].centroid.x(), 19.5f, 1e-4);
  EXPECT_FLOAT_EQ(blobs.blobs[1].area, 72.0f);
  EXPECT_NEAR(blobs.blobs[1].centroid.x(), (6 * 62.5f + 6 * 70.5f) / 12.0f, 1e-4);
  EXPECT_NEAR(blobs.blobs[1].chroma.x(), 190.0f / 370.0f, 1e-4);
}

// A face disc overlapping a skin-coloured panel of another hue (a poster, a beige door): to the
// skin model both are skin, so without the cut they make one blob whose centroid is neither.
// Cut at the change of chromaticity, they are two blobs, and the cut pixels are handed back,
// so the face keeps nearly all of its area and its centroid.
TEST(SkinBlobDetector, CutsTouchingSkinColouredRegionsOfAnotherHue) {
  const SkinModel model = SkinModel::load(default_skin_file());
  const cv::Scalar panel_bgr(178, 167, 155);  // normalised r 0.31, the face 0.46
  cv::Mat bgr(120, 160, CV_8UC3, cv::Scalar(150, 80, 40));
  cv::rectangle(bgr, cv::Rect(60, 20, 70, 60), panel_bgr, cv::FILLED);
  cv::Mat face_only(bgr.size(), CV_8UC1, cv::Scalar(0));
  cv::circle(face_only, {52, 50}, 14, cv::Scalar(255), cv::FILLED);
  bgr.setTo(testing::kSkinBgr, face_only);
  cv::Mat probability;
  model.back_project(bgr, probability);
  ASSERT_GT(probability.at<uint8_t>(50, 100), 128) << "the panel must be skin to the model";
  ASSERT_GT(probability.at<uint8_t>(50, 52), 128);
  const double face_area = cv::countNonZero(face_only);

  SkinBlobConfig uncut;
  uncut.chroma_cut = 0.0;
  SkinBlobDetector plain(uncut);
  cv::Mat mask;
  SkinBlobs blobs;
  plain.process(probability, bgr, mask, blobs);
  ASSERT_EQ(blobs.count, 1) << "precondition: the face and the panel touch";
  EXPECT_GT(blobs.blobs[0].centroid.x(), 70.0f);

  SkinBlobDetector cutting;  // the default cut
  cv::Mat cut_mask;
  cutting.process(probability, bgr, cut_mask, blobs);
  ASSERT_EQ(blobs.count, 2);
  const SkinBlob& face =
      std::abs(blobs.blobs[0].centroid.x() - 52.0f) < std::abs(blobs.blobs[1].centroid.x() - 52.0f)
          ? blobs.blobs[0]
          : blobs.blobs[1];
  EXPECT_NEAR(face.centroid.x(), 52.0f, 1.5f);
  EXPECT_NEAR(face.centroid.y(), 50.0f, 1.0f);
  EXPECT_GT(face.area, 0.9 * face_area);
  EXPECT_LT(face.area, 1.1 * face_area);
  EXPECT_NEAR(
      face.chroma.x(),
      testing::kSkinBgr[2] / (testing::kSkinBgr[0] + testing::kSkinBgr[1] + testing::kSkinBgr[2]),
      0.02);
  // The mask is the skin, not the skin minus the cut.
  EXPECT_EQ(cv::countNonZero(cut_mask != mask), 0);
}

TEST(SkinPrepare, DistanceImageIsZeroAtBlobCentresAndGrowsAway) {
  const SkinModel model = SkinModel::load(default_skin_file());
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar(150, 80, 40));
  cv::circle(img, {50, 50}, 12, testing::kSkinBgr, cv::FILLED);
  SkinConfig config;
  SkinPrepare prepare(model, config);
  SkinMeasurement m;
  prepare.process(frame_from(img), m);
  ASSERT_EQ(m.blobs.count, 1);
  EXPECT_NEAR(m.blobs.blobs[0].centroid.x(), 50.0f, 0.5f);
  EXPECT_LT(m.distance.at<float>(50, 50), 1.0f);
  EXPECT_GT(m.distance.at<float>(50, 58), m.distance.at<float>(50, 52));
  EXPECT_GT(m.distance.at<float>(50, 80), m.distance.at<float>(50, 58));
  EXPECT_FLOAT_EQ(m.distance.at<float>(110, 150), static_cast<float>(config.truncate_px));
  model::ModelView view;
  view.mask = model::PartMask::kTorsoHead;
  view.cameras[0].head = {50.0f, 50.0f};
  EXPECT_LT(skin_score(view, m), 1.0f);
  view.mask = model::PartMask::kFullBody;
  view.cameras[0].hand_l = {-100.0f, 0.0f};  // outside: truncation
  view.cameras[0].hand_r = {150.0f, 110.0f};
  EXPECT_NEAR(skin_score(view, m),
              (m.distance.at<float>(50, 50) + 2.0f * static_cast<float>(config.truncate_px)) / 3.0f,
              1e-4);
  // Parts the projector says show no skin (a face turned away, a palm behind the torso or out
  // of the image) cost hidden_part_px wherever they project.
  view.cameras[0].hand_l_visible = false;
  view.cameras[0].face_visible = false;
  const float hidden = static_cast<float>(config.hidden_part_px);
  EXPECT_NEAR(skin_score(view, m), (2.0f * hidden + static_cast<float>(config.truncate_px)) / 3.0f,
              1e-4);
  view.mask = model::PartMask::kTorsoHead;
  EXPECT_FLOAT_EQ(skin_score(view, m), hidden);
}

// The distance image is transformed only on the box around the skin and the centroid lines:
// it must hold exactly the whole-image transforms' values, for blobs near the borders and far
// apart (a box nearly the whole image) as for one blob in the middle.
TEST(SkinPrepare, BoxedDistanceImageIsTheWholeImageTransform) {
  const SkinModel model = SkinModel::load(default_skin_file());
  for (const bool apart : {false, true}) {
    cv::Mat img(120, 160, CV_8UC3, cv::Scalar(150, 80, 40));
    cv::circle(img, {50, 50}, 12, testing::kSkinBgr, cv::FILLED);
    if (apart) {
      cv::ellipse(img, {150, 110}, {14, 5}, 30.0, 0.0, 360.0, testing::kSkinBgr, cv::FILLED);
      cv::rectangle(img, {0, 0}, {6, 20}, testing::kSkinBgr, cv::FILLED);
    }
    SkinConfig config;
    SkinPrepare prepare(model, config);
    SkinMeasurement m;
    prepare.process(frame_from(img), m);
    ASSERT_GE(m.blobs.count, apart ? 2 : 1);
    // The whole-image formula: d_blob + centroid_weight * d_centroid, truncated.
    cv::Mat inverted, d_blob, markers(img.size(), CV_8UC1, cv::Scalar(255)), d_centroid;
    cv::bitwise_not(m.mask, inverted);
    cv::distanceTransform(inverted, d_blob, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    const auto pixel = [&](const Eigen::Vector2f& p) {
      return cv::Point(std::clamp(static_cast<int>(p.x() + 0.5f), 0, img.cols - 1),
                       std::clamp(static_cast<int>(p.y() + 0.5f), 0, img.rows - 1));
    };
    for (int i = 0; i < m.blobs.count; ++i) {
      const SkinBlob& b = m.blobs.blobs[i];
      const float reach = std::max(0.0f, b.half_length_px - b.half_width_px);
      cv::line(markers, pixel(b.centroid + reach * b.axis), pixel(b.centroid - reach * b.axis),
               cv::Scalar(0), 1, cv::LINE_8);
    }
    cv::distanceTransform(markers, d_centroid, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    cv::Mat expected;
    cv::scaleAdd(d_centroid, config.centroid_weight, d_blob, expected);
    cv::threshold(expected, expected, config.truncate_px, 0.0, cv::THRESH_TRUNC);
    ASSERT_EQ(m.distance.size(), expected.size());
    EXPECT_EQ(cv::countNonZero(m.distance != expected), 0) << (apart ? "far apart" : "one blob");
    // Not trivially so: the image holds values below the truncation.
    double lowest = 0.0;
    cv::minMaxLoc(m.distance, &lowest);
    EXPECT_LT(lowest, 1.0);
  }
}

// A bare forearm and its hand make one long skin blob. Measured from the centroid point, a
// palm near the far end cost centroid_weight times its distance up the arm; measured from the
// principal axis, it costs nothing while it lies on the bar, and a disc (a face) keeps its point.
TEST(SkinPrepare, LongBlobsMeasureTheCentroidTermFromTheirAxis) {
  const SkinModel model = SkinModel::load(default_skin_file());
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar(150, 80, 40));
  cv::rectangle(img, cv::Rect(20, 56, 80, 9), testing::kSkinBgr, cv::FILLED);  // x 20..99
  cv::circle(img, {135, 30}, 10, testing::kSkinBgr, cv::FILLED);
  SkinConfig config;
  ASSERT_TRUE(config.centroid_along_axis);
  SkinPrepare along_axis(model, config);
  SkinMeasurement m;
  along_axis.process(frame_from(img), m);
  ASSERT_EQ(m.blobs.count, 2);
  const Eigen::Vector2f bar_centroid = m.blobs.blobs[0].centroid;
  ASSERT_NEAR(bar_centroid.x(), 59.5f, 0.5f);
  // 30 px from the centroid, 10 px in from the end: on the axis segment.
  EXPECT_LT(m.distance.at<float>(60, 90), 1.0f);
  EXPECT_LT(m.distance.at<float>(60, 29), 1.0f);
  // Off the bar the distance still grows, and beyond its end the segment ends.
  EXPECT_GT(m.distance.at<float>(75, 90), 10.0f);
  EXPECT_GT(m.distance.at<float>(60, 110), m.distance.at<float>(60, 102));
  // The disc: zero only at its centre.
  EXPECT_LT(m.distance.at<float>(30, 135), 1.0f);
  EXPECT_NEAR(m.distance.at<float>(30, 141), static_cast<float>(config.centroid_weight) * 6.0f,
              0.6f);

  config.centroid_along_axis = false;
  SkinPrepare at_centroid(model, config);
  at_centroid.process(frame_from(img), m);
  EXPECT_NEAR(m.distance.at<float>(60, 90),
              static_cast<float>(config.centroid_weight) * (90.0f - bar_centroid.x()), 1.0f);
}

TEST(SkinBlobDetector, ReportsTheLongAxisAndHalfExtentsOfABar) {
  const SkinModel model = SkinModel::load(default_skin_file());
  cv::Mat bgr(120, 160, CV_8UC3, cv::Scalar(150, 80, 40));
  // A 60 x 12 px bar turned 30 degrees (image y down), and a disc.
  const cv::RotatedRect bar({60.0f, 60.0f}, {60.0f, 12.0f}, 30.0f);
  cv::Point2f corners[4];
  bar.points(corners);
  std::vector<cv::Point> polygon(corners, corners + 4);
  cv::fillConvexPoly(bgr, polygon, testing::kSkinBgr);
  cv::circle(bgr, {130, 30}, 10, testing::kSkinBgr, cv::FILLED);
  cv::Mat probability;
  model.back_project(bgr, probability);
  SkinBlobDetector detector;
  cv::Mat mask;
  SkinBlobs blobs;
  detector.process(probability, bgr, mask, blobs);
  ASSERT_EQ(blobs.count, 2);
  const SkinBlob& b = blobs.blobs[0];
  const float angle = std::atan2(b.axis.y(), b.axis.x());
  const float want = 30.0f * static_cast<float>(M_PI) / 180.0f;
  // The axis is a direction: either sense.
  EXPECT_LT(
      std::min(std::abs(angle - want), std::abs(std::abs(angle - want) - static_cast<float>(M_PI))),
      0.03f)
      << angle;
  EXPECT_NEAR(b.half_length_px, 30.0f, 2.0f);
  EXPECT_NEAR(b.half_width_px, 6.0f, 1.5f);
  const SkinBlob& disc = blobs.blobs[1];
  EXPECT_NEAR(disc.half_length_px, disc.half_width_px, 1.0f);
}

}  // namespace
}  // namespace hmc::cues
