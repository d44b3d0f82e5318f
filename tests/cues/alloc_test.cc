// Counts heap allocations during per-particle evaluations. This executable replaces the global
// operator new to count; it holds no other test so the counter sees only what it measures.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>
#include <random>
#include <vector>

#include "cues/combined/cue_likelihood.h"
#include "cues/skin/skin_adaptation.h"
#include "test_scene.h"

namespace {
std::atomic<long> g_allocations{0};
}

// These replacements pair malloc with free by design; GCC 12 at -O3 sees the inlined
// operator new and warns about a new/free mismatch that is not one.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace hmc::cues {
namespace {

TEST(CueLikelihoodAllocations, NoneInPerParticleEvaluation) {
  const testing::Scene scene;
  const model::State truth = scene.test_state();
  const SkinModel skin =
      SkinModel::load(std::filesystem::path(HMC_SOURCE_DIR) / "config/skin/default.yaml");
  PreprocessedFrame frame;
  scene.render(truth, frame);
  EdgeMeasurement ed;
  SkinMeasurement sd;
  Blobs3DMeasurement b3;
  ColourMeasurement c;
  EdgePrepare().process(frame, ed);
  SkinPrepare(skin).process(frame, sd);
  Blobs3DPrepare(skin, *scene.rig).process(frame, b3);
  ColourPrepare colour;
  colour.process(frame, c);
  model::ModelView view;
  scene.project(truth, model::PartMask::kFullBody, view);
  colour.learn_reference(view, c);
  colour.process(frame, c);
  CuesConfig config;
  config.cues = {"ed", "sd", "3d", "c"};
  CueLikelihood likelihood(*scene.body, *scene.projector, config);
  likelihood.set_frame({&ed, &sd, &b3, &c, scene.T_W_C});
  std::mt19937 rng(1);
  std::vector<model::State> states;
  for (int i = 0; i < 100; ++i)
    states.push_back(testing::perturb(truth, scene.body->limits(), rng).x);
  double sum = 0.0;
  const long before = g_allocations.load();
  for (const model::State& x : states) {
    sum += likelihood.log_likelihood(x, model::PartMask::kFullBody);
    sum += likelihood.log_likelihood(x, model::PartMask::kTorsoHead);
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0);
  EXPECT_LT(sum, 0.0);
  // The counter works: a vector allocates.
  std::vector<int> v(10);
  EXPECT_GT(g_allocations.load(), after);
}

TEST(PrepareAllocations, SteadyStateStagesReuseTheirBuffers) {
  const testing::Scene scene;
  PreprocessedFrame frame;
  scene.render(scene.test_state(), frame);
  EdgePrepare edges;
  EdgeMeasurement ed;
  ColourPrepare colour;
  ColourMeasurement c;
  const SkinModel skin =
      SkinModel::load(std::filesystem::path(HMC_SOURCE_DIR) / "config/skin/default.yaml");
  Blobs3DConfig b3_config;
  b3_config.use_face_detector = false;
  Blobs3DPrepare blobs3d(skin, *scene.rig, b3_config);
  Blobs3DMeasurement b3;
  edges.process(frame, ed);
  colour.process(frame, c);
  blobs3d.process(frame, b3);
  const uchar* ed_data = ed.distance.data;
  const uchar* c_data = c.bins.data;
  const uchar* motion_data = b3.motion.data;
  ASSERT_NE(motion_data, nullptr) << "the 3d cue's motion gate is on by default";
  const uchar* disparity_data = b3.disparity.data;
  ASSERT_NE(disparity_data, nullptr) << "the 3d cue's body depth is on by default";
  frame.t_left_ns += 100'000'000;
  edges.process(frame, ed);
  colour.process(frame, c);
  blobs3d.process(frame, b3);
  EXPECT_EQ(ed.distance.data, ed_data);
  EXPECT_EQ(c.bins.data, c_data);
  EXPECT_EQ(b3.motion.data, motion_data);
  EXPECT_EQ(b3.disparity.data, disparity_data);
}

TEST(PrepareAllocations, SkinAdaptationLearnsAndRetablesWithoutAllocating) {
  // The tracker learns and hands a new chroma to both skin stages every tracked frame.
  const SkinModel skin = SkinModel::soriano_locus();
  SkinChromaLearner learner(skin);
  AdaptiveSkinModel adaptive(skin);
  cv::Mat face(40, 40, CV_8UC3, cv::Scalar(96, 134, 198));
  cv::Mat out;
  adaptive.back_project(face, out);
  const long before = g_allocations.load();
  for (int i = 0; i < 10; ++i) {
    learner.learn(face, {20.0f, 20.0f}, 10.0f);
    adaptive.set_chroma(learner.chroma());
    adaptive.back_project(face, out);
  }
  EXPECT_TRUE(adaptive.adapted());
  EXPECT_EQ(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace hmc::cues
