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
  // A crop of the default head, as hmc-fake-rig --crop serves, on a PTU.
  model::StereoCalibration cameras =
      model::central_crop(model::default_stereo_calibration(), width, width * 3 / 4);
  cameras.ptu = model::PtuMount{};
  SyntheticWorld world(config, cameras, kConfig / "skeletons");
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
