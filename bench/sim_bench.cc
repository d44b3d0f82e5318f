// What hmc-fake-rig --ptu spends per served stereo pair: the synthetic world rendered at the
// head's angles, at the served size, with the head still (the background cache hits) or
// turning a little every frame (as the gaze loop moves it; the background is rendered again).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "model/calibration.h"
#include "sim/render/scene.h"
#include "sim/render/subject.h"
#include "sim/synth/synthetic_world.h"

namespace hmc::sim {
namespace {

const std::filesystem::path kConfig = std::filesystem::path(HMC_SOURCE_DIR) / "config";

/// The default head, its central width x height window (a crop, as --crop serves).
model::StereoCalibration served_cameras(int width, int height) {
  model::StereoCalibration c = model::default_stereo_calibration();
  for (auto* camera : {&c.left, &c.right}) {
    camera->K(0, 2) -= 0.5 * (camera->width - width);
    camera->K(1, 2) -= 0.5 * (camera->height - height);
    camera->width = width;
    camera->height = height;
  }
  c.ptu = model::PtuMount{};
  return c;
}

void BM_RenderWorldPair(benchmark::State& st) {
  const int width = static_cast<int>(st.range(0));
  const bool turning = st.range(1) != 0;
  const bool cluttered = st.range(2) != 0;
  WorldConfig config;
  config.motion = "procedural:crossing";
  config.subject = load_subject(kConfig, 1);
  config.scene_name = cluttered ? "cluttered" : "plain";
  config.scene = load_scene_config(kConfig, config.scene_name);
  config.placement.subject_height_m = config.subject.height_m;
  SyntheticWorld world(config, served_cameras(width, width * 3 / 4), kConfig / "skeletons");
  StereoImages images;
  uint64_t frame = 0;
  for (auto _ : st) {
    const double t = static_cast<double>(frame) / 30.0;
    world.render(frame, t, turning ? 0.002 * static_cast<double>(frame % 200) : 0.0, 0.0, images);
    benchmark::DoNotOptimize(images.left.data);
    ++frame;
  }
}
BENCHMARK(BM_RenderWorldPair)
    ->ArgNames({"width", "turning", "cluttered"})
    ->Args({320, 0, 0})
    ->Args({320, 1, 0})
    ->Args({320, 1, 1})
    ->Args({640, 1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace hmc::sim

BENCHMARK_MAIN();
