// The gaze loop closed over a real pseudo-terminal: GazeController -> FlirPtu -> the PTU-D46
// simulator (moving in real time), with the head angles read back through pan_tilt_at(). A
// head walks sideways out of the fixed field of view; with the loop it must stay in view.
// No images are rendered here (that is the fake rig's closed loop); "in view" is the head's
// angle from the optical axis against the camera's half field of view.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "drivers/ptu/flir_ptu.h"
#include "pipeline/gaze/gaze_controller.h"
#include "sim/ptu/ptu_simulator.h"

namespace hmc::pipeline {
namespace {

using namespace std::chrono_literals;

constexpr double kHalfFovRad = 0.35;  // a 40 deg wide camera
constexpr double kWalkSpeed_m_s = 0.5;
constexpr double kDistance_m = 2.5;
constexpr double kDurationS = 4.0;  // at least; longer until kMinFrames were seen
// Enough frames for the in-view fraction to mean something. A loaded machine measures less
// often than every 20 ms, so the walk goes on until this many frames (a deadline only bounds a
// hang: at kMaxDurationS the head is 66 deg to the side, well inside the unit's pan range).
constexpr int kMinFrames = 50;
constexpr double kMaxDurationS = 12.0;

Eigen::Vector3d head_at(double t_s) { return {-0.5 + kWalkSpeed_m_s * t_s, -0.1, kDistance_m}; }

bool in_view(const GazeError& e) {
  return std::abs(e.pan_rad) < kHalfFovRad && std::abs(e.tilt_rad) < kHalfFovRad * 0.75;
}

TEST(GazeLoop, KeepsAPersonWalkingSidewaysInView) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("hmc_gaze_loop_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  sim::PtuSimConfig sim_config;
  sim_config.link_path = (dir / "ttyPTU").string();
  sim::PtuSimulator unit(sim_config);
  drivers::PtuConfig ptu_config;
  ptu_config.port = sim_config.link_path;
  ptu_config.poll_period_ms = 20;
  drivers::FlirPtu ptu(ptu_config);
  const model::PtuMount mount;  // camera on the rotation axes, W = PTU base
  GazeController gaze(GazeConfig{}, mount, ptu.limits());

  // Each new measurement of the unit is one "frame": the estimate is the true head position.
  int frames = 0, frames_in_view = 0, frames_in_fixed_view = 0, commands = 0;
  ASSERT_TRUE(ptu.wait_for(
      [](const drivers::PanTiltState& s, const drivers::PanTiltStats&) { return s.valid; }, 2s));
  uint64_t seen = ptu.state().measurements;
  const int64_t t0 = ptu.state().t_ns;
  while (true) {
    ASSERT_TRUE(ptu.wait_for([&](const drivers::PanTiltState& s,
                                 const drivers::PanTiltStats&) { return s.measurements > seen; },
                             2s));
    const drivers::PanTiltState s = ptu.state();
    seen = s.measurements;
    const double t_s = static_cast<double>(s.t_ns - t0) * 1e-9;
    if ((t_s > kDurationS && frames >= kMinFrames) || t_s > kMaxDurationS) break;
    const auto at = ptu.pan_tilt_at(s.t_ns);
    ASSERT_TRUE(at.has_value());
    const Eigen::Vector3d head_W = head_at(t_s);
    ++frames;
    if (in_view(gaze_error(mount, head_W, at->pan_rad, at->tilt_rad))) ++frames_in_view;
    if (in_view(gaze_error(mount, head_W, 0.0, 0.0))) ++frames_in_fixed_view;
    GazeInput in;
    in.t_ns = s.t_ns;
    in.status = pf::TrackStatus::kTracking;
    in.head_W = head_W;
    in.pan_rad = at->pan_rad;
    in.tilt_rad = at->tilt_rad;
    if (const auto cmd = gaze.update(in)) {
      ++commands;
      ptu.set_speed(cmd->pan_speed_rad_s, cmd->tilt_speed_rad_s);
      ptu.move_to(cmd->pan_rad, cmd->tilt_rad);
    }
  }
  const double with_loop = static_cast<double>(frames_in_view) / frames;
  const double fixed = static_cast<double>(frames_in_fixed_view) / frames;
  std::printf(
      "head in view: %.1f%% of %d frames with the gaze loop, %.1f%% with a fixed head, over "
      "%.1f s\n",
      100.0 * with_loop, frames, 100.0 * fixed, static_cast<double>(ptu.state().t_ns - t0) * 1e-9);
  EXPECT_GE(frames, kMinFrames);
  EXPECT_GT(commands, 0);
  EXPECT_GE(with_loop, 0.95);
  EXPECT_LT(fixed, 0.8);  // the scenario does leave the fixed field of view
  EXPECT_EQ(ptu.stats().commands_refused, 0u);
  EXPECT_EQ(ptu.stats().error_replies, 0u);
  // The head really turned: the unit ends up pointing right, near the person.
  EXPECT_GT(unit.angles().pan_rad, 0.3);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hmc::pipeline
