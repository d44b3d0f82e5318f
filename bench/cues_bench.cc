// Per-frame cost of each cue stage at 320x240 and 640x480, and per-particle score cost, on a
// drawn person (tests/cues/test_scene.h).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <random>
#include <vector>

#include "cues/combined/cue_likelihood.h"
#include "cues/preprocess/preprocessor.h"
#include "test_scene.h"

namespace hmc::cues {
namespace {

cv::Size size_of(const benchmark::State& state) {
  return state.range(0) == 320 ? cv::Size(320, 240) : cv::Size(640, 480);
}

SkinModel load_skin() {
  return SkinModel::load(std::filesystem::path(HMC_SOURCE_DIR) / "config/skin/default.yaml");
}

struct Fixture {
  explicit Fixture(cv::Size size) : scene(size) { scene.render(scene.test_state(), frame); }
  testing::Scene scene;
  PreprocessedFrame frame;
};

void BM_Preprocess(benchmark::State& state) {
  const model::StereoRig rig(model::default_stereo_calibration(), size_of(state));
  Preprocessor pre(rig);
  StereoFrame in;
  in.left = cv::Mat(480, 640, CV_8UC3);
  cv::randu(in.left, 0, 255);
  in.right = in.left.clone();
  PreprocessedFrame out;
  for (auto _ : state) {
    pre.process(in, out);
    benchmark::DoNotOptimize(out.left.data);
  }
}
BENCHMARK(BM_Preprocess)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

void BM_EdgePrepare(benchmark::State& state) {
  Fixture f(size_of(state));
  EdgePrepare prepare;
  EdgeMeasurement m;
  for (auto _ : state) {
    f.frame.t_left_ns += 100'000'000;
    prepare.process(f.frame, m);
    benchmark::DoNotOptimize(m.distance.data);
  }
}
BENCHMARK(BM_EdgePrepare)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

void BM_SkinPrepare(benchmark::State& state) {
  const SkinModel skin = load_skin();
  Fixture f(size_of(state));
  SkinPrepare prepare(skin);
  SkinMeasurement m;
  for (auto _ : state) {
    prepare.process(f.frame, m);
    benchmark::DoNotOptimize(m.distance.data);
  }
}
BENCHMARK(BM_SkinPrepare)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

void BM_Blobs3DPrepare(benchmark::State& state) {
  const SkinModel skin = load_skin();
  Fixture f(size_of(state));
  Blobs3DConfig config;
  config.use_face_detector = state.range(1) != 0;
  Blobs3DPrepare prepare(skin, *f.scene.rig, config);
  Blobs3DMeasurement m;
  for (auto _ : state) {
    prepare.process(f.frame, m);
    benchmark::DoNotOptimize(m.point_count);
  }
}
BENCHMARK(BM_Blobs3DPrepare)
    ->ArgNames({"size", "face"})
    ->Args({320, 0})
    ->Args({320, 1})
    ->Args({640, 0})
    ->Args({640, 1})
    ->Unit(benchmark::kMillisecond);

void BM_ColourPrepare(benchmark::State& state) {
  Fixture f(size_of(state));
  ColourPrepare prepare;
  ColourMeasurement m;
  for (auto _ : state) {
    prepare.process(f.frame, m);
    benchmark::DoNotOptimize(m.bins.data);
  }
}
BENCHMARK(BM_ColourPrepare)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

/// Per-particle: forward kinematics + projection + the enabled cues' scores.
void BM_ParticleLikelihood(benchmark::State& state) {
  const SkinModel skin = load_skin();
  Fixture f(cv::Size(320, 240));
  static const std::array<const char*, 4> kSets{"ed,sd", "ed,sd,3d", "ed,sd,3d,c", "3d"};
  const char* set = kSets[state.range(0)];
  state.SetLabel(set);
  EdgeMeasurement ed;
  SkinMeasurement sd;
  Blobs3DMeasurement b3;
  ColourMeasurement c;
  EdgePrepare().process(f.frame, ed);
  SkinPrepare(skin).process(f.frame, sd);
  Blobs3DPrepare(skin, *f.scene.rig).process(f.frame, b3);
  ColourPrepare colour;
  colour.process(f.frame, c);
  model::ModelView view;
  f.scene.project(f.scene.test_state(), model::PartMask::kFullBody, view);
  colour.learn_reference(view, c);
  colour.process(f.frame, c);
  CuesConfig config;
  config.cues.clear();
  const CueSet cues = parse_cue_set(set);
  for (int i = 0; i < kCueCount; ++i) {
    if (cues.on[i]) config.cues.emplace_back(kCueNames[i]);
  }
  CueLikelihood likelihood(*f.scene.body, *f.scene.projector, config);
  likelihood.set_frame({&ed, &sd, &b3, &c, f.scene.T_W_C});
  std::mt19937 rng(1);
  std::vector<model::State> states;
  for (int i = 0; i < 256; ++i) {
    states.push_back(testing::perturb(f.scene.test_state(), f.scene.body->limits(), rng).x);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        likelihood.log_likelihood(states[i++ & 255], model::PartMask::kFullBody));
  }
}
BENCHMARK(BM_ParticleLikelihood)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

/// Per-particle, edges + skin, projecting both cameras, against BM_ParticleLikelihood/ed,sd,
/// which projects the left one only as the tracker does (projector.project_right: no cue reads
/// the right camera's contour).
void BM_ParticleLikelihoodBothCameras(benchmark::State& state) {
  const SkinModel skin = load_skin();
  Fixture f(cv::Size(320, 240));
  EdgeMeasurement ed;
  SkinMeasurement sd;
  EdgePrepare().process(f.frame, ed);
  SkinPrepare(skin).process(f.frame, sd);
  model::ProjectorConfig both;
  both.project_right = true;
  const model::Projector projector(*f.scene.body, *f.scene.rig, both);
  CuesConfig config;
  config.cues = {"ed", "sd"};
  CueLikelihood likelihood(*f.scene.body, projector, config);
  likelihood.set_frame({&ed, &sd, nullptr, nullptr, f.scene.T_W_C});
  std::mt19937 rng(1);
  std::vector<model::State> states;
  for (int i = 0; i < 256; ++i) {
    states.push_back(testing::perturb(f.scene.test_state(), f.scene.body->limits(), rng).x);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        likelihood.log_likelihood(states[i++ & 255], model::PartMask::kFullBody));
  }
}
BENCHMARK(BM_ParticleLikelihoodBothCameras)->Unit(benchmark::kMicrosecond);

/// Per-particle score alone (projection excluded), edges + skin.
void BM_EdgeSkinScoreOnly(benchmark::State& state) {
  const SkinModel skin = load_skin();
  Fixture f(cv::Size(320, 240));
  EdgeMeasurement ed;
  SkinMeasurement sd;
  EdgePrepare().process(f.frame, ed);
  SkinPrepare(skin).process(f.frame, sd);
  model::ModelView view;
  f.scene.project(f.scene.test_state(), model::PartMask::kFullBody, view);
  state.counters["contour_points"] = view.cameras[0].contour_count;
  for (auto _ : state) {
    benchmark::DoNotOptimize(edge_score(view, ed) + skin_score(view, sd));
  }
}
BENCHMARK(BM_EdgeSkinScoreOnly)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace hmc::cues

BENCHMARK_MAIN();
