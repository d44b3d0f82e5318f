// Per-frame cost of the colour-free person detector at 320x240 on a rendered person 2.5 m
// away in front of a textured wall 1 m behind her, with a bystander (sim::SyntheticWorld,
// rectified by the Preprocessor, block-matched as Blobs3DPrepare does); with the floor given
// and with the floor estimated. The block matching itself is Blobs3DPrepare's cost, not
// counted here.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/calib3d.hpp>

#include "cues/person/person_detector.h"
#include "cues/preprocess/preprocessor.h"
#include "model/calibration.h"
#include "model/stereo_rig.h"
#include "sim/synth/synthetic_world.h"

namespace hmc::cues {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  Fixture() : calib(model::default_stereo_calibration()), rig(calib, cv::Size(320, 240)) {
    const fs::path config = fs::path(HMC_SOURCE_DIR) / "config";
    sim::WorldConfig w;
    w.motion = "procedural:reach";
    w.subject = sim::load_subject(config, 1);
    w.placement.subject_height_m = w.subject.height_m;
    w.scene = sim::load_scene_config(config, "plain");
    w.scene.objects[0].centre[2] = 1.0;
    w.scene.objects[0].surface.pattern = sim::SurfacePattern::kNoise;
    w.scene.objects[0].surface.accent_bgr = {60.0, 70.0, 80.0};
    sim::BystanderConfig b;
    b.motion = "procedural:wave";
    b.placement = w.placement;
    b.placement.distance_m = 3.2;
    b.placement.lateral_m = 0.8;
    b.subject = sim::load_subject(config, 2);
    b.placement.subject_height_m = b.subject.height_m;
    w.bystanders.push_back(b);
    sim::SyntheticWorld world(w, calib, config / "skeletons");
    sim::StereoImages images;
    world.render(0, 0.5, 0.0, 0.0, images);
    StereoFrame in;
    in.left = images.left;
    in.right = images.right;
    Preprocessor pre(rig);
    pre.process(in, frame);
    cv::Ptr<cv::StereoBM> bm = cv::StereoBM::create(48, 11);
    bm->setTextureThreshold(10);
    bm->setUniquenessRatio(10);
    bm->compute(frame.grey_left, frame.grey_right, disparity);
    input.disparity = disparity;
    input.fx = rig.fx();
    input.fy = rig.fy();
    input.cx = rig.cx();
    input.cy = rig.cy();
    input.fx_baseline = rig.fx() * rig.baseline_m();
    model::FloorPlane floor;
    floor.point_W = Eigen::Vector3d(0.0, w.placement.camera_height_m, 0.0);
    floor.up_W = Eigen::Vector3d(0.0, -1.0, 0.0);
    floor_C = floor_in_camera(floor, frame.T_W_C);
  }
  model::StereoCalibration calib;
  model::StereoRig rig;
  PreprocessedFrame frame;
  cv::Mat disparity;
  PersonInput input;
  PlaneC floor_C;
};

// Arg: 1 = floor given, 0 = estimated.
void BM_PersonDetector(benchmark::State& state) {
  Fixture f;
  if (state.range(0) != 0) f.input.floor_C = f.floor_C;
  PersonDetector detector;
  PersonMeasurement m;
  detector.process(f.input, m);
  for (auto _ : state) {
    detector.process(f.input, m);
    benchmark::DoNotOptimize(m.candidates.data());
  }
  state.counters["candidates"] = static_cast<double>(m.candidates.size());
}
BENCHMARK(BM_PersonDetector)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hmc::cues

BENCHMARK_MAIN();
