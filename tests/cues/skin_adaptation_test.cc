#include "cues/skin/skin_adaptation.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "cues/skin/skin_cue.h"
#include "cues/skin/skin_model.h"

namespace hmc::cues {
namespace {

// Colours of the synthetic cluttered room: a tanned subject's skin and the wooden side table.
// Both lie inside the generic skin locus; they differ by ~0.02 in normalised g.
const cv::Vec3b kSkin(96, 134, 198);
const cv::Vec3b kWood(80, 125, 170);

/// A blue scene with a face disc of skin and a wooden panel, with sensor-like noise so the
/// learnt spread is not degenerate.
cv::Mat scene(uint32_t seed) {
  // A blue wall, far outside the skin locus.
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar(150, 90, 50));
  cv::circle(img, cv::Point(40, 40), 15, cv::Scalar(kSkin[0], kSkin[1], kSkin[2]), cv::FILLED);
  cv::rectangle(img, cv::Rect(90, 60, 50, 40), cv::Scalar(kWood[0], kWood[1], kWood[2]),
                cv::FILLED);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.5);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uint8_t>(p[c] + noise(rng));
    }
  }
  return img;
}

TEST(SkinAdaptation, NarrowsTheModelToTheFaceChromaAndFallsBackWhenNotTracking) {
  const SkinModel generic = SkinModel::soriano_locus();
  // Precondition: the generic model cannot tell the wood from the skin.
  ASSERT_GT(generic.probability(kSkin[0], kSkin[1], kSkin[2]), 0.5f);
  ASSERT_GT(generic.probability(kWood[0], kWood[1], kWood[2]), 0.5f);

  SkinAdaptationConfig config;
  config.warmup_frames = 5;  // the default uses the first frame's chroma; test a warm-up too
  SkinChromaLearner learner(generic, config);
  AdaptiveSkinModel adaptive(generic, config);
  EXPECT_FALSE(learner.chroma().valid) << "nothing learnt yet: the generic model";
  for (int i = 0; i < config.warmup_frames; ++i) {
    EXPECT_TRUE(learner.learn(scene(static_cast<uint32_t>(i)), {40.0f, 40.0f}, 10.0f));
    if (i + 1 < config.warmup_frames) {
      EXPECT_FALSE(learner.chroma().valid) << "still warming up";
    }
  }
  const SkinChroma chroma = learner.chroma();
  ASSERT_TRUE(chroma.valid);
  const double s = kSkin[0] + kSkin[1] + kSkin[2];
  EXPECT_NEAR(chroma.mean.x(), kSkin[2] / s, 0.005);
  EXPECT_NEAR(chroma.mean.y(), kSkin[1] / s, 0.005);

  adaptive.set_chroma(chroma);
  ASSERT_TRUE(adaptive.adapted());
  EXPECT_GT(adaptive.probability(kSkin[0], kSkin[1], kSkin[2]), 0.5f) << "the face stays skin";
  EXPECT_LT(adaptive.probability(kWood[0], kWood[1], kWood[2]), 0.1f) << "the wood is not skin";

  // The whole image: the wooden panel drops out of the back-projection, the face does not.
  const cv::Mat img = scene(99);
  cv::Mat p;
  adaptive.back_project(img, p);
  EXPECT_GT(cv::mean(p(cv::Rect(33, 33, 14, 14)))[0], 128.0);
  // Below the blob threshold (0.25) on the wood but for isolated noisy pixels, which the
  // blob detector's opening removes (see SkinPrepareDropsTheWoodBlobOnceAdapted); the generic
  // model passes all of it.
  const cv::Rect wood(95, 65, 40, 30);
  EXPECT_LT(cv::countNonZero(p(wood) > 64), wood.area() / 10);
  cv::Mat pg;
  generic.back_project(img, pg);
  EXPECT_GT(cv::countNonZero(pg(wood) > 64), wood.area() * 9 / 10);

  // Not tracking (the tracker hands over an invalid chroma): the generic model again.
  SkinChroma off = chroma;
  off.valid = false;
  adaptive.set_chroma(off);
  EXPECT_FALSE(adaptive.adapted());
  EXPECT_FLOAT_EQ(adaptive.probability(kWood[0], kWood[1], kWood[2]),
                  generic.probability(kWood[0], kWood[1], kWood[2]));
  cv::Mat q, g;
  adaptive.back_project(img, q);
  generic.back_project(img, g);
  EXPECT_EQ(cv::countNonZero(q != g), 0);

  // Track lost: the learner forgets the person.
  learner.reset();
  EXPECT_FALSE(learner.chroma().valid);
  EXPECT_NE(learner.chroma().version, chroma.version);
}

TEST(SkinAdaptation, LearnsNothingFromAHeadOffTheSkin) {
  const SkinModel generic = SkinModel::soriano_locus();
  SkinChromaLearner learner(generic);
  // A head estimate on the blue wall: no pixel passes the generic model.
  EXPECT_FALSE(learner.learn(scene(1), {100.0f, 20.0f}, 10.0f));
  EXPECT_EQ(learner.frames_learnt(), 0);
}

// A head estimate half off a face in front of a wooden wall: the disc holds face and wood, both
// skin to the generic model. The disparity map puts the face at the head's 8 px and the wood at
// 5 px (further back): the depth gate learns the face alone, without it the mean is dragged
// towards the wood.
TEST(SkinAdaptation, DepthGateLearnsOnlyThePixelsAtTheHeadsDepth) {
  const SkinModel generic = SkinModel::soriano_locus();
  cv::Mat img(120, 160, CV_8UC3, cv::Scalar(kWood[0], kWood[1], kWood[2]));
  cv::circle(img, cv::Point(40, 40), 15, cv::Scalar(kSkin[0], kSkin[1], kSkin[2]), cv::FILLED);
  cv::Mat disparity(img.size(), CV_16SC1, cv::Scalar(5 * 16));
  cv::circle(disparity, cv::Point(40, 40), 15, cv::Scalar(8 * 16), cv::FILLED);
  // A patch without a match on the face: the gate skips it rather than guessing.
  disparity(cv::Rect(36, 36, 4, 4)).setTo(-16);
  const double s = kSkin[0] + kSkin[1] + kSkin[2];
  const double skin_g = kSkin[1] / s;
  const double wood_g = kWood[1] / static_cast<double>(kWood[0] + kWood[1] + kWood[2]);
  ASSERT_GT(std::abs(skin_g - wood_g), 0.01);

  SkinAdaptationConfig config;
  config.warmup_frames = 1;
  const SkinAdaptationConfig gate_on = config;
  SkinChromaLearner gated(generic, config);
  ASSERT_TRUE(gated.learn(img, {52.0f, 40.0f}, 10.0f, {&disparity, 8.0}));
  EXPECT_NEAR(gated.chroma().mean.y(), skin_g, 1e-3);

  SkinChromaLearner ungated(generic, config);
  ASSERT_TRUE(ungated.learn(img, {52.0f, 40.0f}, 10.0f));
  EXPECT_GT(std::abs(ungated.chroma().mean.y() - skin_g), 0.25 * std::abs(wood_g - skin_g));

  config.depth_gate = false;
  SkinChromaLearner switched_off(generic, config);
  ASSERT_TRUE(switched_off.learn(img, {52.0f, 40.0f}, 10.0f, {&disparity, 8.0}));
  EXPECT_DOUBLE_EQ(switched_off.chroma().mean.y(), ungated.chroma().mean.y());

  // A head at the wood's depth learns the wood; one at neither depth learns nothing.
  SkinChromaLearner at_wall(generic, gate_on);
  ASSERT_TRUE(at_wall.learn(img, {52.0f, 40.0f}, 10.0f, {&disparity, 5.0}));
  EXPECT_NEAR(at_wall.chroma().mean.y(), wood_g, 1e-3);
  SkinChromaLearner nowhere(generic, gate_on);
  EXPECT_FALSE(nowhere.learn(img, {52.0f, 40.0f}, 10.0f, {&disparity, 20.0}));

  const cv::Mat small(60, 80, CV_16SC1, cv::Scalar(16));
  EXPECT_THROW(gated.learn(img, {52.0f, 40.0f}, 10.0f, {&small, 8.0}), std::invalid_argument);
}

TEST(SkinAdaptation, SkinPrepareDropsTheWoodBlobOnceAdapted) {
  const SkinModel generic = SkinModel::soriano_locus();
  const SkinAdaptationConfig adapt;
  SkinChromaLearner learner(generic, adapt);
  for (int i = 0; i < adapt.warmup_frames; ++i) learner.learn(scene(i), {40.0f, 40.0f}, 10.0f);
  SkinConfig config;
  SkinPrepare prepare(generic, config, adapt);
  PreprocessedFrame f;
  f.left = scene(7);
  f.right = f.left.clone();
  cv::cvtColor(f.left, f.grey_left, cv::COLOR_BGR2GRAY);
  cv::cvtColor(f.right, f.grey_right, cv::COLOR_BGR2GRAY);
  SkinMeasurement m;
  prepare.process(f, m);
  EXPECT_EQ(m.blobs.count, 2) << "generic model: the face and the wood";
  prepare.set_skin_chroma(learner.chroma());
  prepare.process(f, m);
  ASSERT_EQ(m.blobs.count, 1) << "adapted: the face only";
  EXPECT_NEAR(m.blobs.blobs[0].centroid.x(), 40.0f, 2.0f);
  EXPECT_NEAR(m.blobs.blobs[0].centroid.y(), 40.0f, 2.0f);
}

TEST(SkinAdaptation, ConfigRejectsAnUnnestedTableSize) {
  const SkinModel generic = SkinModel::soriano_locus();
  SkinAdaptationConfig config;
  config.bins = 100;  // not a multiple of the generic model's 32
  EXPECT_THROW(AdaptiveSkinModel(generic, config), config::ConfigError);
}

}  // namespace
}  // namespace hmc::cues
