#include <gtest/gtest.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "cues/combined/cue_likelihood.h"
#include "cues/combined/cues_config.h"
#include "test_scene.h"

namespace hmc::cues {
namespace {

/// Every cue's measurement of one rendered frame.
struct Measured {
  explicit Measured(const testing::Scene& scene, const model::State& truth)
      : skin(SkinModel::load(std::filesystem::path(HMC_SOURCE_DIR) / "config/skin/default.yaml")) {
    scene.render(truth, frame);
    EdgeConfig ed_config;
    ed_config.use_motion_mask = false;  // one still frame: nothing moves
    EdgePrepare(ed_config).process(frame, ed);
    SkinPrepare(skin).process(frame, sd);
    Blobs3DPrepare(skin, *scene.rig).process(frame, blobs3d);
    ColourPrepare colour_prepare;
    colour_prepare.process(frame, c);
    model::ModelView view;
    scene.project(truth, model::PartMask::kFullBody, view);
    colour_prepare.learn_reference(view, c);
    colour_prepare.process(frame, c);
  }
  FrameMeasurements pointers(const testing::Scene& scene) const {
    return {&ed, &sd, &blobs3d, &c, scene.T_W_C};
  }
  SkinModel skin;
  PreprocessedFrame frame;
  EdgeMeasurement ed;
  SkinMeasurement sd;
  Blobs3DMeasurement blobs3d;
  ColourMeasurement c;
};

CuesConfig config_with(const std::string& cues) {
  CuesConfig config;
  config.cues.clear();
  for (int i = 0; i < kCueCount; ++i) {
    if (parse_cue_set(cues).on[i]) config.cues.emplace_back(kCueNames[i]);
  }
  return config;
}

class CuePeak : public ::testing::TestWithParam<std::string> {};

// The likelihood at the true pose beats >= 95% of perturbations of >= 10 cm or >= 0.3 rad.
// The skin cues alone are tested only on perturbations that move the head or a hand by 8 cm or
// more, since they see nothing else.
TEST_P(CuePeak, TruePoseBeatsPerturbations) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  const Measured measured(scene, truth);
  CueLikelihood likelihood(*scene.body, *scene.projector, config_with(GetParam()));
  likelihood.set_frame(measured.pointers(scene));
  CueTerms truth_terms;
  const double at_truth = likelihood.evaluate(truth, model::PartMask::kFullBody, &truth_terms);
  for (int i = 0; i < kCueCount; ++i) {
    if (likelihood.cue_set().on[i]) {
      EXPECT_TRUE(truth_terms.present[i]) << kCueNames[i] << " absent at the truth";
    }
  }
  const bool skin_only =
      !likelihood.cue_set().has(Cue::kEdges) && !likelihood.cue_set().has(Cue::kColour);
  std::mt19937 rng(42);
  int tried = 0, beaten = 0;
  while (tried < 200) {
    const testing::Perturbation p = testing::perturb(truth, scene.body->limits(), rng);
    const model::Pose a = scene.body->pose(truth), b = scene.body->pose(p.x);
    const double head_moved = (a.joints[model::kHeadJoint] - b.joints[model::kHeadJoint]).norm();
    const double hands_moved = std::max((a.hand_centre_l - b.hand_centre_l).norm(),
                                        (a.hand_centre_r - b.hand_centre_r).norm());
    if (skin_only && std::max(head_moved, hands_moved) < 0.08) continue;
    ++tried;
    const double perturbed = likelihood.log_likelihood(p.x, model::PartMask::kFullBody);
    if (at_truth > perturbed) ++beaten;
  }
  RecordProperty("beaten_of_200", beaten);
  EXPECT_GE(beaten, 190) << GetParam() << ": the truth beat " << beaten << " of " << tried;
}

INSTANTIATE_TEST_SUITE_P(Cues, CuePeak,
                         ::testing::Values("ed", "sd", "3d", "c", "ed,sd", "ed,sd,3d"));

TEST(CueLikelihood, TorsoHeadMaskIgnoresTheArms) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  const Measured measured(scene, truth);
  CueLikelihood likelihood(*scene.body, *scene.projector, config_with("ed,sd,3d,c"));
  likelihood.set_frame(measured.pointers(scene));
  model::State arms = truth;
  arms[model::kShoulderLAbd] += 0.6;
  arms[model::kElbowR] += 0.8;
  EXPECT_DOUBLE_EQ(likelihood.log_likelihood(truth, model::PartMask::kTorsoHead),
                   likelihood.log_likelihood(arms, model::PartMask::kTorsoHead));
  EXPECT_GT(likelihood.log_likelihood(truth, model::PartMask::kFullBody),
            likelihood.log_likelihood(arms, model::PartMask::kFullBody));
  model::State torso = truth;
  torso[model::kTorsoX] += 0.15;
  EXPECT_GT(likelihood.log_likelihood(truth, model::PartMask::kTorsoHead),
            likelihood.log_likelihood(torso, model::PartMask::kTorsoHead));
}

TEST(CueLikelihood, ParallelEvaluationIsDeterministic) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  const Measured measured(scene, truth);
  CueLikelihood likelihood(*scene.body, *scene.projector, config_with("ed,sd,3d,c"));
  likelihood.set_frame(measured.pointers(scene));
  std::mt19937 rng(7);
  std::vector<model::State> states;
  for (int i = 0; i < 256; ++i)
    states.push_back(testing::perturb(truth, scene.body->limits(), rng).x);
  std::vector<double> serial(states.size()), parallel(states.size());
  for (std::size_t i = 0; i < states.size(); ++i) {
    serial[i] = likelihood.log_likelihood(states[i], model::PartMask::kFullBody);
  }
  tbb::parallel_for(std::size_t{0}, states.size(), [&](std::size_t i) {
    parallel[i] = likelihood.log_likelihood(states[i], model::PartMask::kFullBody);
  });
  EXPECT_EQ(serial, parallel);
}

TEST(CueLikelihood, AbsentCueContributesNothing) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  Measured measured(scene, truth);
  measured.blobs3d.point_count = 0;
  measured.blobs3d.head = -1;
  measured.blobs3d.hands = {-1, -1};
  measured.blobs3d.hand_candidate_count = 0;
  measured.blobs3d.disparity.release();  // no body-depth term either
  CueLikelihood with_3d(*scene.body, *scene.projector, config_with("ed,sd,3d"));
  CueLikelihood without_3d(*scene.body, *scene.projector, config_with("ed,sd"));
  with_3d.set_frame(measured.pointers(scene));
  without_3d.set_frame(measured.pointers(scene));
  model::State x = truth;
  x[model::kTorsoX] += 0.1;
  CueTerms terms;
  EXPECT_DOUBLE_EQ(with_3d.evaluate(x, model::PartMask::kFullBody, &terms),
                   without_3d.log_likelihood(x, model::PartMask::kFullBody));
  EXPECT_FALSE(terms.present[static_cast<int>(Cue::kBlobs3D)]);
  EXPECT_FALSE(terms.body_depth_present);
  EXPECT_FALSE(with_3d.detections().head_W.has_value());
}

// The rig's floor costs only a pelvis below FloorPriorConfig::min_pelvis_height_m, by the
// Gaussian shortfall, whatever the cues say; a rig without a floor or the prior at 0 costs nothing.
TEST(CueLikelihood, TheFloorPriorCostsOnlyAPelvisBelowItsBound) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  const Measured measured(scene, truth);
  model::StereoCalibration with_floor = scene.calib;
  const double pelvis_y = scene.body->pose(truth).joints[model::kTorsoJoint].y();
  // W's y points down: the floor 0.9 m under the pelvis, level.
  with_floor.floor =
      model::FloorPlane{Eigen::Vector3d(0.3, pelvis_y + 0.9, 2.0), Eigen::Vector3d(0.0, -1.0, 0.0)};
  const model::StereoRig floor_rig(with_floor, scene.rig->processing_size());
  const model::Projector floor_projector(*scene.body, floor_rig);
  CuesConfig config = config_with("ed,sd,3d");
  CueLikelihood plain(*scene.body, *scene.projector, config);
  CueLikelihood floored(*scene.body, floor_projector, config);
  config.floor.min_pelvis_height_m = 0.0;
  CueLikelihood prior_off(*scene.body, floor_projector, config);
  for (CueLikelihood* l : {&plain, &floored, &prior_off}) l->set_frame(measured.pointers(scene));

  for (const model::PartMask mask : {model::PartMask::kFullBody, model::PartMask::kTorsoHead}) {
    CueTerms terms;
    EXPECT_DOUBLE_EQ(floored.evaluate(truth, mask, &terms), plain.log_likelihood(truth, mask));
    EXPECT_EQ(terms.pelvis_below_floor_bound_m, 0.0f);
    model::State sunk = truth;
    sunk[model::kTorsoY] += 0.8;  // pelvis 0.1 m above the floor, 0.2 m under the bound
    const double shortfall = 0.2, sigma = FloorPriorConfig{}.sigma_m;
    EXPECT_NEAR(floored.evaluate(sunk, mask, &terms),
                plain.log_likelihood(sunk, mask) - shortfall * shortfall / (2 * sigma * sigma),
                1e-9);
    EXPECT_NEAR(terms.pelvis_below_floor_bound_m, shortfall, 1e-6);
    EXPECT_DOUBLE_EQ(terms.log_likelihood, floored.log_likelihood(sunk, mask));
    EXPECT_DOUBLE_EQ(prior_off.log_likelihood(sunk, mask), plain.log_likelihood(sunk, mask));
  }
}

TEST(CueLikelihood, ExposesDetectionsAndRejectsMissingMeasurements) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  const Measured measured(scene, truth);
  CueLikelihood likelihood(*scene.body, *scene.projector, config_with("ed,sd,3d"));
  FrameMeasurements missing = measured.pointers(scene);
  missing.blobs3d = nullptr;
  try {
    likelihood.set_frame(missing);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'3d'"), std::string::npos) << e.what();
  }
  likelihood.set_frame(measured.pointers(scene));
  const Detections d = likelihood.detections();
  ASSERT_TRUE(d.head_W.has_value());
  const model::Pose pose = scene.body->pose(truth);
  // The drawn head's skin blob triangulates near the model head (silhouette centre depth).
  EXPECT_LT((*d.head_W - pose.joints[model::kHeadJoint]).norm(), 0.12);
  EXPECT_EQ(d.hand_count, 2);
}

TEST(CuesConfig, StrictLoadingAndCueNames) {
  const CuesConfig c = config::load_string<CuesConfig>(
      "cues: [ed, 3d]\ned: {sigma: 4}\n3d: {sigma: 0.2, face: {min_neighbors: 4}}\n");
  EXPECT_TRUE(c.cue_set().has(Cue::kEdges));
  EXPECT_TRUE(c.cue_set().has(Cue::kBlobs3D));
  EXPECT_FALSE(c.cue_set().has(Cue::kSkin));
  EXPECT_DOUBLE_EQ(c.blobs3d.sigma, 0.2);
  EXPECT_EQ(c.blobs3d.face.min_neighbors, 4);
  EXPECT_THROW(config::load_string<CuesConfig>("cues: [ed, edges]\n"), config::ConfigError);
  EXPECT_THROW(config::load_string<CuesConfig>("cues: [ed, ed]\n"), config::ConfigError);
  EXPECT_THROW(config::load_string<CuesConfig>("sd: {sigmma: 3}\n"), config::ConfigError);
  EXPECT_DOUBLE_EQ(config::load_string<CuesConfig>("floor: {min_pelvis_height_m: 0}\n")
                       .floor.min_pelvis_height_m,
                   0.0);
  EXPECT_THROW(config::load_string<CuesConfig>("floor: {min_pelvis_height: 0.3}\n"),
               config::ConfigError);
  EXPECT_THROW(config::load_string<CuesConfig>("floor: {sigma_m: 0}\n"), config::ConfigError);
  EXPECT_EQ(parse_cue_set(" ed, sd,3d ").to_string(), "ed,sd,3d");
  EXPECT_EQ(parse_cue_set("c").to_string(), "c");
  EXPECT_THROW(parse_cue_set("ed,,sd"), std::invalid_argument);
  EXPECT_THROW(parse_cue_set("ed,skin"), std::invalid_argument);
  EXPECT_THROW(parse_cue_set(""), std::invalid_argument);
  EXPECT_EQ(skin_model_path(CuesConfig{}, "/etc/hmc"),
            std::filesystem::path("/etc/hmc/skin/default.yaml"));
}

// /etc/hmc/tracker.yaml names skin/default.yaml, which the package ships in the shared data.
TEST(CuesConfig, ASkinModelNotBesideTheConfigIsTakenFromTheSharedData) {
  namespace fs = std::filesystem;
  const fs::path root =
      fs::path(::testing::TempDir()) / ("hmc_skin_resolve_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path etc = root / "etc/hmc", shared = root / "usr/share/hmc/config";
  fs::create_directories(etc);
  fs::create_directories(shared / "skin");
  std::ofstream(shared / "skin/default.yaml") << "# shared\n";

  CuesConfig c;
  resolve_skin_model(c, etc, shared);
  EXPECT_EQ(c.sd.skin_model, (shared / "skin/default.yaml").string());

  // One beside the config wins (a user's own model in /etc/hmc/skin/).
  fs::create_directories(etc / "skin");
  std::ofstream(etc / "skin/default.yaml") << "# mine\n";
  CuesConfig mine;
  resolve_skin_model(mine, etc, shared);
  EXPECT_EQ(mine.sd.skin_model, "skin/default.yaml");
  EXPECT_EQ(skin_model_path(mine, etc), etc / "skin/default.yaml");

  // In neither place: unchanged, so loading it names the file beside the config.
  CuesConfig missing;
  missing.sd.skin_model = "skin/other.yaml";
  resolve_skin_model(missing, etc, shared);
  EXPECT_EQ(missing.sd.skin_model, "skin/other.yaml");
  fs::remove_all(root);
}

}  // namespace
}  // namespace hmc::cues
