// Per-particle cost of the body model: forward kinematics and projection into both cameras,
// the work every likelihood evaluation starts with; and the per-frame cost of the inverse
// kinematics (an arm reaching a skin blob, the proposals' work; a whole-body fit to joints,
// the oracle's).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "model/arm_reach.h"
#include "model/body_model.h"
#include "model/calibration.h"
#include "model/joint_fit.h"
#include "model/projector.h"
#include "model/stereo_rig.h"

namespace hmc::model {
namespace {

std::vector<State> random_states(const BodyModel& model, int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<State> states(n);
  for (State& x : states) {
    x = model.neutral_state(2.5);
    for (int i = 0; i < kStateDim; ++i) x[i] += 0.3 * u(rng);
    model.limits().clamp(x);
  }
  return states;
}

void BM_ForwardKinematics(benchmark::State& st) {
  const BodyModel model;
  const auto states = random_states(model, 256);
  Pose pose;
  size_t i = 0;
  for (auto _ : st) {
    model.pose(states[i++ % states.size()], pose);
    benchmark::DoNotOptimize(pose);
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_Project(benchmark::State& st) {
  const BodyModel model;
  const StereoRig rig(default_stereo_calibration(), cv::Size(320, 240));
  ProjectorConfig config;
  config.hidden_part_removal = st.range(0) != 0;
  config.project_right = st.range(1) != 0;
  const Projector projector(model, rig, config);
  const auto states = random_states(model, 256);
  std::vector<Pose> poses(states.size());
  for (size_t k = 0; k < states.size(); ++k) model.pose(states[k], poses[k]);
  const Eigen::Isometry3d T_W_C = rig.T_W_C(0.0, 0.0);
  ModelView view;
  size_t i = 0;
  for (auto _ : st) {
    projector.project(poses[i++ % poses.size()], T_W_C, PartMask::kFullBody, view);
    benchmark::DoNotOptimize(view);
  }
  st.counters["contour_pts"] = view.cameras[0].contour_total;
}
BENCHMARK(BM_Project)
    ->ArgNames({"hidden_removal", "right"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1});

// One arm reaching the hand centre of another random state (a blob the arm may not reach).
void BM_ArmReach(benchmark::State& st) {
  const BodyModel model;
  const auto states = random_states(model, 256);
  std::vector<Eigen::Vector3d> targets(states.size());
  for (size_t k = 0; k < states.size(); ++k) targets[k] = model.pose(states[k]).hand_centre_l;
  size_t i = 0;
  for (auto _ : st) {
    State x = states[i % states.size()];
    const double miss = reach(model, Arm::kLeft, targets[(i * 7 + 3) % targets.size()], x);
    ++i;
    benchmark::DoNotOptimize(miss);
  }
}
BENCHMARK(BM_ArmReach);

// The whole body fitted to the joints of another random state, from the neutral pose.
void BM_JointFit(benchmark::State& st) {
  const BodyModel model;
  const auto states = random_states(model, 64);
  std::vector<JointSet> targets(states.size());
  for (size_t k = 0; k < states.size(); ++k) targets[k] = model.pose(states[k]).joints;
  size_t i = 0;
  for (auto _ : st) {
    const JointFit fit =
        fit_state_to_joints(model, targets[i++ % targets.size()], model.neutral_state(2.5));
    benchmark::DoNotOptimize(fit);
  }
}
BENCHMARK(BM_JointFit);

}  // namespace
}  // namespace hmc::model

BENCHMARK_MAIN();
