// Gaze controller properties against a simple pan-tilt plant (moves to its target at the
// commanded speed): converges to centre, respects limits and rates, holds while searching,
// sweeps when lost.
#include "pipeline/gaze/gaze_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

namespace hmc::pipeline {
namespace {

constexpr int64_t kFramePeriodNs = 33'333'333;  // 30 Hz
constexpr double kFramePeriodS = 1.0 / 30.0;

drivers::PanTiltLimits d46_limits() {
  const double res = 185.1428 * M_PI / (180.0 * 3600.0);
  drivers::PanTiltLimits l;
  l.pan_min_rad = -3090 * res;
  l.pan_max_rad = 3090 * res;
  l.tilt_min_rad = -907 * res;
  l.tilt_max_rad = 604 * res;
  l.pan_speed_max_rad_s = 2902 * res;
  l.tilt_speed_max_rad_s = 2902 * res;
  l.pan_resolution_rad = res;
  l.tilt_resolution_rad = res;
  return l;
}

/// The unit: each axis runs to its target at the commanded speed.
struct Plant {
  double pan = 0.0, tilt = 0.0;
  GazeCommand cmd{0.0, 0.0, 0.1, 0.1};
  void step(double dt) {
    auto move = [&](double& x, double target, double speed) {
      const double d = target - x;
      x += std::clamp(d, -speed * dt, speed * dt);
    };
    move(pan, cmd.pan_rad, cmd.pan_speed_rad_s);
    move(tilt, cmd.tilt_rad, cmd.tilt_speed_rad_s);
  }
};

/// A camera 8 cm above and 3 cm in front of the tilt axis, base 1.2 m up the robot.
model::PtuMount offset_mount() {
  model::PtuMount m;
  m.T_W_base.translation() = Eigen::Vector3d(0.0, -1.2, 0.0);
  m.T_tilt_cam.translation() = Eigen::Vector3d(0.0, -0.08, 0.03);
  return m;
}

struct LoopRecord {
  std::vector<GazeCommand> commands;
  std::vector<int64_t> command_t_ns;
  Plant plant;
};

LoopRecord run_loop(GazeController& gaze, const std::function<Eigen::Vector3d(double)>& head_at,
                    double seconds, pf::TrackStatus status = pf::TrackStatus::kTracking) {
  LoopRecord r;
  for (int i = 0; i < static_cast<int>(seconds * 30); ++i) {
    GazeInput in;
    in.t_ns = 1'000'000'000 + i * kFramePeriodNs;
    in.status = status;
    in.head_W = head_at(i * kFramePeriodS);
    in.pan_rad = r.plant.pan;
    in.tilt_rad = r.plant.tilt;
    if (const auto cmd = gaze.update(in)) {
      r.plant.cmd = *cmd;
      r.commands.push_back(*cmd);
      r.command_t_ns.push_back(in.t_ns);
    }
    r.plant.step(kFramePeriodS);
  }
  return r;
}

TEST(GazeGeometry, AimPutsThePointOnTheOpticalAxis) {
  const model::PtuMount mount = offset_mount();
  const Eigen::Vector3d head_W(1.0, -1.6, 2.5);  // right, above the head unit, 2.5 m ahead
  const auto aim = gaze_aim(mount, head_W, 0.0, 0.0);
  const GazeError e = gaze_error(mount, head_W, aim[0], aim[1]);
  EXPECT_NEAR(e.pan_rad, 0.0, 1e-9);
  EXPECT_NEAR(e.tilt_rad, 0.0, 1e-9);
  EXPECT_GT(aim[0], 0.3);  // right: positive pan
  EXPECT_GT(aim[1], 0.0);  // up: positive tilt
  const Eigen::Vector3d p_cam = mount.T_W_cam(aim[0], aim[1]).inverse() * head_W;
  EXPECT_GT(p_cam.z(), 0.0);
  EXPECT_NEAR(p_cam.x(), 0.0, 1e-9);
  EXPECT_NEAR(p_cam.y(), 0.0, 1e-9);
}

TEST(GazeGeometry, ErrorSignsFollowTheImage) {
  const model::PtuMount mount;  // camera on the axes, W = base
  const GazeError right_up = gaze_error(mount, Eigen::Vector3d(0.5, -0.5, 2.0), 0.0, 0.0);
  EXPECT_NEAR(right_up.pan_rad, std::atan2(0.5, 2.0), 1e-12);
  EXPECT_GT(right_up.tilt_rad, 0.0);
  const GazeError centred = gaze_error(mount, Eigen::Vector3d(0.0, 0.0, 3.0), 0.0, 0.0);
  EXPECT_DOUBLE_EQ(centred.pan_rad, 0.0);
  EXPECT_DOUBLE_EQ(centred.tilt_rad, 0.0);
}

TEST(GazeController, ConvergesToTheImageCentreAndThenStopsCommanding) {
  GazeConfig config;
  GazeController gaze(config, offset_mount(), d46_limits());
  const Eigen::Vector3d head_W(1.2, -1.9, 2.5);
  const LoopRecord r = run_loop(
      gaze, [&](double) { return head_W; }, 6.0);
  ASSERT_FALSE(r.commands.empty());
  const GazeError e = gaze_error(offset_mount(), head_W, r.plant.pan, r.plant.tilt);
  EXPECT_LE(std::abs(e.pan_rad), config.deadband_rad);
  EXPECT_LE(std::abs(e.tilt_rad), config.deadband_rad);
  // Settled: the last command is well before the end.
  EXPECT_LT(r.command_t_ns.back(), 1'000'000'000 + int64_t{4'000'000'000});
}

TEST(GazeController, FollowsAPersonWalkingSideways) {
  GazeConfig config;
  GazeController gaze(config, {}, d46_limits());
  // 0.6 m/s across at 3 m: up to 0.2 rad/s of pan.
  auto head_at = [](double t) { return Eigen::Vector3d(-1.5 + 0.6 * t, 0.0, 3.0); };
  LoopRecord r;
  int frames_off_centre = 0;
  for (int i = 0; i < 150; ++i) {
    GazeInput in;
    in.t_ns = i * kFramePeriodNs;
    in.status = pf::TrackStatus::kTracking;
    in.head_W = head_at(i * kFramePeriodS);
    in.pan_rad = r.plant.pan;
    in.tilt_rad = r.plant.tilt;
    if (const auto cmd = gaze.update(in)) r.plant.cmd = *cmd;
    r.plant.step(kFramePeriodS);
    const GazeError e = gaze_error({}, in.head_W, r.plant.pan, r.plant.tilt);
    if (i > 60 && std::abs(e.pan_rad) > 2 * config.deadband_rad) ++frames_off_centre;
  }
  EXPECT_EQ(frames_off_centre, 0);
}

TEST(GazeController, NeverCommandsPastTheLimits) {
  GazeConfig config;
  const drivers::PanTiltLimits limits = d46_limits();
  GazeController gaze(config, {}, limits);
  // Behind on the right and high up, then behind on the left and low: beyond what the unit
  // can reach (its pan stops short of +-160 deg).
  auto head_at = [](double t) {
    return t < 5.0 ? Eigen::Vector3d(1.0, -6.0, -5.0) : Eigen::Vector3d(-1.0, 6.0, -5.0);
  };
  const LoopRecord r = run_loop(gaze, head_at, 12.0);
  ASSERT_GE(r.commands.size(), 2u);
  const double pan_max = limits.pan_max_rad - config.limit_margin_rad;
  const double pan_min = limits.pan_min_rad + config.limit_margin_rad;
  const double tilt_max = limits.tilt_max_rad - config.limit_margin_rad;
  const double tilt_min = limits.tilt_min_rad + config.limit_margin_rad;
  bool reached_max = false;
  for (const GazeCommand& c : r.commands) {
    EXPECT_LE(c.pan_rad, pan_max + 1e-12);
    EXPECT_GE(c.pan_rad, pan_min - 1e-12);
    EXPECT_LE(c.tilt_rad, tilt_max + 1e-12);
    EXPECT_GE(c.tilt_rad, tilt_min - 1e-12);
    if (c.pan_rad > pan_max - 1e-9 && c.tilt_rad > tilt_max - 1e-9) reached_max = true;
  }
  EXPECT_TRUE(reached_max);
  EXPECT_NEAR(r.commands.back().pan_rad, pan_min, 1e-9);
  EXPECT_NEAR(r.commands.back().tilt_rad, tilt_min, 1e-9);
  EXPECT_GE(r.plant.pan, pan_min - 1e-9);
}

TEST(GazeController, RespectsCommandRateSpeedAndAccelerationLimits) {
  GazeConfig config;
  config.max_speed_rad_s = 0.6;
  config.max_accel_rad_s2 = 1.0;
  config.min_command_period_s = 0.2;
  GazeController gaze(config, {}, d46_limits());
  auto head_at = [](double t) {
    return Eigen::Vector3d(3.0 * std::sin(0.8 * t), 0.8 * std::sin(1.3 * t), 3.0);
  };
  const LoopRecord r = run_loop(gaze, head_at, 10.0);
  ASSERT_GE(r.commands.size(), 10u);
  for (std::size_t i = 0; i < r.commands.size(); ++i) {
    const GazeCommand& c = r.commands[i];
    EXPECT_LE(c.pan_speed_rad_s, config.max_speed_rad_s + 1e-12);
    EXPECT_LE(c.tilt_speed_rad_s, config.max_speed_rad_s + 1e-12);
    EXPECT_GT(c.pan_speed_rad_s, 0.0);
    EXPECT_GT(c.tilt_speed_rad_s, 0.0);
    if (i == 0) continue;
    const double dt = static_cast<double>(r.command_t_ns[i] - r.command_t_ns[i - 1]) * 1e-9;
    EXPECT_GE(dt, config.min_command_period_s - 1e-9);
    const GazeCommand& prev = r.commands[i - 1];
    EXPECT_LE(c.pan_speed_rad_s - prev.pan_speed_rad_s, config.max_accel_rad_s2 * dt + 1e-9);
    EXPECT_LE(c.tilt_speed_rad_s - prev.tilt_speed_rad_s, config.max_accel_rad_s2 * dt + 1e-9);
  }
}

TEST(GazeController, NoCommandInsideTheDeadband) {
  GazeConfig config;
  GazeController gaze(config, {}, d46_limits());
  // 0.04 rad right and 0.03 rad up of the axis: inside a 0.05 rad deadband.
  const Eigen::Vector3d head_W(3.0 * std::tan(0.04), -3.0 * std::tan(0.03), 3.0);
  const LoopRecord r = run_loop(
      gaze, [&](double) { return head_W; }, 2.0);
  EXPECT_TRUE(r.commands.empty());
}

TEST(GazeController, HoldsWhileSearching) {
  GazeConfig config;
  config.sweep_when_lost = true;
  GazeController gaze(config, {}, d46_limits());
  const LoopRecord r = run_loop(
      gaze, [](double) { return Eigen::Vector3d(2.0, 0.0, 2.0); }, 3.0,
      pf::TrackStatus::kSearching);
  EXPECT_TRUE(r.commands.empty());
}

TEST(GazeController, HoldsWhenLostWithoutSweep) {
  GazeConfig config;
  GazeController gaze(config, {}, d46_limits());
  const LoopRecord r = run_loop(
      gaze, [](double) { return Eigen::Vector3d(2.0, 0.0, 2.0); }, 3.0, pf::TrackStatus::kLost);
  EXPECT_TRUE(r.commands.empty());
}

TEST(GazeController, SweepsSlowlyWhenLostStartingWhereThePersonWasLastSeen) {
  GazeConfig config;
  config.sweep_when_lost = true;
  config.sweep_half_width_rad = 0.5;
  config.sweep_speed_rad_s = 0.25;
  GazeController gaze(config, {}, d46_limits());
  // Seen on the left first, so the pan target starts negative.
  GazeInput seen;
  seen.t_ns = 0;
  seen.status = pf::TrackStatus::kTracking;
  seen.head_W = Eigen::Vector3d(-1.0, 0.0, 3.0);
  ASSERT_TRUE(gaze.update(seen).has_value());

  Plant plant;
  std::vector<double> targets;
  for (int i = 1; i < 30 * 12; ++i) {
    GazeInput in;
    in.t_ns = i * kFramePeriodNs;
    in.status = pf::TrackStatus::kLost;
    in.pan_rad = plant.pan;
    in.tilt_rad = plant.tilt;
    if (const auto cmd = gaze.update(in)) {
      EXPECT_DOUBLE_EQ(cmd->pan_speed_rad_s, config.sweep_speed_rad_s);
      EXPECT_DOUBLE_EQ(cmd->tilt_rad, config.sweep_tilt_rad);
      plant.cmd = *cmd;
      targets.push_back(cmd->pan_rad);
    }
    plant.step(kFramePeriodS);
  }
  // 12 s at 0.25 rad/s over a 1 rad span: left edge, right edge, left edge, ...
  ASSERT_GE(targets.size(), 3u);
  EXPECT_DOUBLE_EQ(targets[0], -0.5);
  EXPECT_DOUBLE_EQ(targets[1], 0.5);
  EXPECT_DOUBLE_EQ(targets[2], -0.5);
}

TEST(GazeController, StopsTheSweepWhenThePersonIsFoundAgain) {
  GazeConfig config;
  config.sweep_when_lost = true;
  GazeController gaze(config, {}, d46_limits());
  GazeInput in;
  in.t_ns = 0;
  in.status = pf::TrackStatus::kLost;
  const auto sweep = gaze.update(in);
  ASSERT_TRUE(sweep.has_value());
  ASSERT_DOUBLE_EQ(std::abs(sweep->pan_rad), config.sweep_half_width_rad);
  // Found dead ahead of where the unit has got to: inside the deadband, yet the sweep must end.
  in.t_ns = 1'000'000'000;
  in.status = pf::TrackStatus::kTracking;
  in.pan_rad = 0.3 * sweep->pan_rad;
  in.head_W = Eigen::Vector3d(3.0 * std::tan(in.pan_rad), 0.0, 3.0);
  const auto stop = gaze.update(in);
  ASSERT_TRUE(stop.has_value());
  EXPECT_NEAR(stop->pan_rad, in.pan_rad, 1e-12);
  EXPECT_NEAR(stop->tilt_rad, 0.0, 1e-12);
  // Then it holds.
  in.t_ns += 500'000'000;
  EXPECT_FALSE(gaze.update(in).has_value());
}

TEST(GazeConfig, ValidationNamesTheField) {
  try {
    config::load_string<GazeConfig>("min_speed_rad_s: 2\nmax_speed_rad_s: 1\n", "gaze.yaml");
    FAIL() << "expected an error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("min_speed_rad_s"), std::string::npos) << e.what();
  }
  EXPECT_THROW(config::load_string<GazeConfig>("deadband: 0.1\n"), config::ConfigError);
  EXPECT_THROW(config::load_string<GazeConfig>("deadband_rad: 2\n"), config::ConfigError);
}

TEST(GazeController, LimitsWithNoRoomAreRejected) {
  drivers::PanTiltLimits tiny;
  tiny.pan_max_rad = 0.01;
  tiny.tilt_max_rad = 0.01;
  EXPECT_THROW(GazeController(GazeConfig{}, {}, tiny), std::invalid_argument);
}

}  // namespace
}  // namespace hmc::pipeline
