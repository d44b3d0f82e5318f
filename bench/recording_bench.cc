// A recording's decode rate: stereo frames a second that ReplaySource hands out as fast as it
// can (every frame, no tracker), decoding in next() (decode_threads 0) or ahead on 1..3 threads,
// for PNG (format 0) and raw.zst (format 1) images. The recording is rendered once per format by
// the synthetic world (a person waving in the cluttered room, the cameras' full size, 640x480)
// and written as hmc-synth writes it; its size on disk is printed as a counter.
#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "core/stereo_frame.h"
#include "drivers/recording/recorder.h"
#include "drivers/recording/replay_source.h"
#include "model/calibration.h"
#include "sim/render/scene.h"
#include "sim/render/subject.h"
#include "sim/synth/synthetic_world.h"

namespace hmc {
namespace {

namespace fs = std::filesystem;
const fs::path kConfig = fs::path(HMC_SOURCE_DIR) / "config";
constexpr int kFrames = 60;

// Renders and writes the recording once per process; removed at exit.
class BenchRecording {
 public:
  explicit BenchRecording(const std::string& format)
      : dir_(fs::temp_directory_path() /
             ("hmc-bench-rec-" + std::to_string(::getpid()) + "-" + format)) {
    spdlog::set_level(spdlog::level::warn);  // one "replay: ..." line per run is noise here
    sim::WorldConfig config;
    config.motion = "procedural:wave";
    config.subject = sim::load_subject(kConfig, 1);
    config.scene_name = "cluttered";
    config.scene = sim::load_scene_config(kConfig, config.scene_name);
    config.placement.subject_height_m = config.subject.height_m;
    const model::StereoCalibration cameras = model::default_stereo_calibration();
    sim::SyntheticWorld world(config, cameras, kConfig / "skeletons");
    drivers::RecorderConfig recorder_config;
    recorder_config.image_format = format;
    drivers::Recorder recorder(dir_, cameras, recorder_config);
    sim::StereoImages images;
    StereoFrame frame;
    for (int i = 0; i < kFrames; ++i) {
      world.render(static_cast<uint64_t>(i), i / 30.0, 0.0, 0.0, images);
      frame.seq = static_cast<uint64_t>(i);
      frame.t_left_ns = frame.t_right_ns = 1'000'000'000 + i * 33'333'333LL;
      frame.left = images.left;
      frame.right = images.right;
      recorder.write(frame);
    }
    recorder.close();
    for (const auto& entry : fs::recursive_directory_iterator(dir_)) {
      if (entry.is_regular_file()) bytes_ += entry.file_size();
    }
  }
  ~BenchRecording() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  const fs::path& dir() const { return dir_; }
  /// Bytes on disk, all files.
  uintmax_t bytes() const { return bytes_; }

 private:
  fs::path dir_;
  uintmax_t bytes_ = 0;
};

const BenchRecording& recording(int format) {
  static const BenchRecording png("png");
  static const BenchRecording zstd("raw.zst");
  return format == 0 ? png : zstd;
}

void BM_ReplayDecode(benchmark::State& st) {
  drivers::ReplayConfig config;
  config.loop = true;
  const BenchRecording& rec = recording(static_cast<int>(st.range(0)));
  config.decode_threads = static_cast<int>(st.range(1));
  drivers::ReplaySource source(rec.dir(), config);
  StereoFrame frame;
  for (int i = 0; i < 2 * config.decode_ahead; ++i) source.next(frame);  // fill the ring
  for (auto _ : st) {
    if (!source.next(frame)) st.SkipWithError("the replay ended");
    benchmark::DoNotOptimize(frame.left.data);
  }
  st.SetItemsProcessed(st.iterations());
  st.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
  st.counters["MB_per_frame"] = static_cast<double>(rec.bytes()) / 1e6 / kFrames;
}
BENCHMARK(BM_ReplayDecode)
    ->ArgNames({"format", "decode_threads"})
    ->ArgsProduct({{0, 1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace hmc

BENCHMARK_MAIN();
