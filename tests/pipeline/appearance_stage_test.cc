// The appearance-learning stage (src/pipeline/tracker/appearance_stage.h): the colour reference
// and the person's skin are learnt on tracking frames only, forgotten once lost, and the skin
// reaches the frame `lag` later.
#include "pipeline/tracker/appearance_stage.h"

#include <gtest/gtest.h>

#include "../cues/test_scene.h"

namespace hmc::pipeline {
namespace {

using pf::TrackStatus;

class AppearanceStageTest : public ::testing::Test {
 protected:
  AppearanceStageTest() : generic_(cues::SkinModel::soriano_locus()) {
    state_ = scene_.test_state();
    scene_.render(state_, pre_);
    colour_.process(pre_, colour_measurement_);
    skin_config_.enabled = true;
  }

  AppearanceInput input(uint64_t ordinal, TrackStatus status) const {
    AppearanceInput in;
    in.ordinal = ordinal;
    in.status = status;
    in.state = state_;
    in.pre = &pre_;
    in.blobs3d = &blobs3d_;
    in.colour = &colour_measurement_;
    return in;
  }

  cues::testing::Scene scene_;
  model::State state_;
  cues::PreprocessedFrame pre_;
  cues::Blobs3DMeasurement blobs3d_;  ///< no block-matching map: the skin learner does not gate
  cues::ColourPrepare colour_;
  cues::ColourMeasurement colour_measurement_;
  cues::SkinModel generic_;
  cues::SkinAdaptationConfig skin_config_;
};

TEST_F(AppearanceStageTest, TheColourReferenceIsLearntOnTheFirstTrackingFrameAndForgottenWhenLost) {
  AppearanceStage stage(*scene_.body, *scene_.projector, *scene_.rig, &colour_, nullptr,
                        skin_config_, 1);
  EXPECT_FALSE(stage.adapts_skin()) << "no generic skin model";
  AppearanceUpdate out;
  stage.process(input(0, TrackStatus::kSearching), out);
  EXPECT_FALSE(out.colour_learnt);
  EXPECT_FALSE(colour_.has_reference()) << "nothing learnt before the lock";
  stage.process(input(1, TrackStatus::kTracking), out);
  EXPECT_TRUE(out.colour_learnt);
  EXPECT_TRUE(colour_.has_reference());
  stage.process(input(2, TrackStatus::kTracking), out);
  EXPECT_FALSE(out.colour_learnt) << "learnt once per lock";
  stage.process(input(3, TrackStatus::kSearching), out);
  EXPECT_FALSE(out.colour_forgotten);
  EXPECT_TRUE(colour_.has_reference()) << "searching keeps it; only a loss forgets";
  stage.process(input(4, TrackStatus::kLost), out);
  EXPECT_TRUE(out.colour_forgotten);
  EXPECT_FALSE(colour_.has_reference());
  stage.process(input(5, TrackStatus::kTracking), out);
  EXPECT_TRUE(out.colour_learnt) << "relearnt on the next lock";
  EXPECT_FALSE(out.skin.valid) << "no skin adaptation";
}

TEST_F(AppearanceStageTest, TheSkinIsLearntWhileTrackingAndReachesTheFrameLagLater) {
  constexpr int kLag = 2;
  AppearanceStage stage(*scene_.body, *scene_.projector, *scene_.rig, nullptr, &generic_,
                        skin_config_, kLag);
  ASSERT_TRUE(stage.adapts_skin());
  AppearanceUpdate out;
  stage.process(input(0, TrackStatus::kSearching), out);
  EXPECT_FALSE(out.skin.valid) << "the generic model while searching";
  EXPECT_FALSE(stage.skin_for_frame(0 + kLag).valid);
  EXPECT_FALSE(stage.skin_for_frame(1).valid) << "the first lag frames have no source frame";

  stage.process(input(1, TrackStatus::kTracking), out);
  ASSERT_TRUE(out.skin.valid) << "learnt from the drawn face";
  const double s =
      cues::testing::kSkinBgr[0] + cues::testing::kSkinBgr[1] + cues::testing::kSkinBgr[2];
  EXPECT_NEAR(out.skin.mean.x(), cues::testing::kSkinBgr[2] / s, 0.02) << "normalised r";
  const cues::SkinChroma used = stage.skin_for_frame(1 + kLag);
  EXPECT_TRUE(used.valid);
  EXPECT_EQ(used.mean, out.skin.mean);
  EXPECT_EQ(used.version, out.skin.version);
  EXPECT_FALSE(stage.skin_for_frame(1 + kLag - 1).valid) << "frame 2 uses frame 0's: searching";

  stage.process(input(2, TrackStatus::kSearching), out);
  EXPECT_FALSE(out.skin.valid) << "not locked: the generic model";
  stage.process(input(3, TrackStatus::kLost), out);
  EXPECT_FALSE(out.skin.valid);
  EXPECT_FALSE(stage.skin_for_frame(3 + kLag).valid);
  EXPECT_TRUE(stage.skin_for_frame(1 + kLag).valid) << "an earlier frame's entry is kept";
}

TEST_F(AppearanceStageTest, WithNeitherModelNothingChanges) {
  skin_config_.enabled = false;
  AppearanceStage stage(*scene_.body, *scene_.projector, *scene_.rig, nullptr, &generic_,
                        skin_config_, 1);
  EXPECT_FALSE(stage.adapts_skin());
  AppearanceUpdate out;
  out.colour_learnt = true;  // a stale value: process() resets the whole update
  stage.process(input(0, TrackStatus::kTracking), out);
  EXPECT_FALSE(out.colour_learnt);
  EXPECT_FALSE(out.skin.valid);
  EXPECT_FALSE(stage.skin_for_frame(1).valid);
}

}  // namespace
}  // namespace hmc::pipeline
