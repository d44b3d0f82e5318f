#include "pipeline/gaze/gaze_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hmc::pipeline {
namespace {

constexpr int kAimIterations = 8;
constexpr double kAimTolerance_rad = 1e-9;

}  // namespace

void GazeConfig::validate() const {
  if (min_speed_rad_s > max_speed_rad_s) {
    throw config::ConfigError("min_speed_rad_s (" + std::to_string(min_speed_rad_s) +
                              ") must not exceed max_speed_rad_s (" +
                              std::to_string(max_speed_rad_s) + ")");
  }
  if (sweep_speed_rad_s > max_speed_rad_s) {
    throw config::ConfigError("sweep_speed_rad_s (" + std::to_string(sweep_speed_rad_s) +
                              ") must not exceed max_speed_rad_s (" +
                              std::to_string(max_speed_rad_s) + ")");
  }
}

GazeError gaze_error(const model::PtuMount& mount, const Eigen::Vector3d& p_W, double pan_rad,
                     double tilt_rad) {
  const Eigen::Vector3d p_cam = mount.T_W_cam(pan_rad, tilt_rad).inverse() * p_W;
  return {std::atan2(p_cam.x(), p_cam.z()),
          std::atan2(-p_cam.y(), std::hypot(p_cam.x(), p_cam.z()))};
}

std::array<double, 2> gaze_aim(const model::PtuMount& mount, const Eigen::Vector3d& p_W,
                               double pan_rad, double tilt_rad) {
  for (int i = 0; i < kAimIterations; ++i) {
    const GazeError e = gaze_error(mount, p_W, pan_rad, tilt_rad);
    pan_rad += e.pan_rad;
    tilt_rad += e.tilt_rad;
    if (std::abs(e.pan_rad) + std::abs(e.tilt_rad) < kAimTolerance_rad) break;
  }
  // Pan units turn less than a full circle, so the aim is the one within half a turn of
  // straight ahead (a head behind on the left is reached by turning left).
  return {std::remainder(pan_rad, 2.0 * M_PI), tilt_rad};
}

GazeController::GazeController(const GazeConfig& config, const model::PtuMount& mount,
                               const drivers::PanTiltLimits& limits)
    : config_(config), mount_(mount), limits_(limits) {
  try {
    config_.validate();
  } catch (const config::ConfigError& e) {
    throw config::ConfigError(std::string("gaze: ") + e.what());
  }
  const double m = config_.limit_margin_rad;
  if (limits_.pan_min_rad + m > limits_.pan_max_rad - m ||
      limits_.tilt_min_rad + m > limits_.tilt_max_rad - m) {
    throw std::invalid_argument(
        "gaze: the pan-tilt limits leave no room inside gaze.limit_margin_rad (" +
        std::to_string(m) + " rad); lower the margin or check the unit's limits");
  }
}

void GazeController::reset() {
  last_.reset();
  last_from_tracking_ = true;
  last_command_ns_ = 0;
  pan_speed_ = 0.0;
  tilt_speed_ = 0.0;
  have_update_ = false;
  sweep_direction_ = 0.0;
}

double GazeController::clamp_pan(double pan_rad) const {
  return std::clamp(pan_rad, limits_.pan_min_rad + config_.limit_margin_rad,
                    limits_.pan_max_rad - config_.limit_margin_rad);
}

double GazeController::clamp_tilt(double tilt_rad) const {
  return std::clamp(tilt_rad, limits_.tilt_min_rad + config_.limit_margin_rad,
                    limits_.tilt_max_rad - config_.limit_margin_rad);
}

double GazeController::ramp(double wanted, double previous, double dt_s) const {
  // A move starts at the minimum speed; from there the commanded speed changes at most
  // max_accel per second.
  const double from = std::max(previous, config_.min_speed_rad_s);
  const double step = config_.max_accel_rad_s2 * dt_s;
  return std::clamp(wanted, from - step, from + step);
}

std::optional<GazeCommand> GazeController::update(const GazeInput& in) {
  const double dt_s = have_update_
                          ? std::max(0.0, static_cast<double>(in.t_ns - last_update_ns_) * 1e-9)
                          : config_.min_command_period_s;
  have_update_ = true;
  last_update_ns_ = in.t_ns;
  switch (in.status) {
    case pf::TrackStatus::kTracking:
      sweep_direction_ = 0.0;
      return tracking(in, dt_s);
    case pf::TrackStatus::kLost:
      if (config_.sweep_when_lost) return sweeping(in);
      break;
    case pf::TrackStatus::kSearching:
      break;
  }
  // Hold: no new motion, and a later move starts slowly again.
  pan_speed_ = 0.0;
  tilt_speed_ = 0.0;
  return std::nullopt;
}

std::optional<GazeCommand> GazeController::tracking(const GazeInput& in, double dt_s) {
  const GazeError e = gaze_error(mount_, in.head_W, in.pan_rad, in.tilt_rad);
  const std::array<double, 2> aim = gaze_aim(mount_, in.head_W, in.pan_rad, in.tilt_rad);
  if (aim[0] != 0.0) last_seen_side_ = aim[0] > 0.0 ? 1.0 : -1.0;

  const bool pan_moves = std::abs(e.pan_rad) > config_.deadband_rad;
  const bool tilt_moves = std::abs(e.tilt_rad) > config_.deadband_rad;
  auto speed_for = [&](double error, double& speed, double unit_min, double unit_max) {
    double wanted = std::clamp(config_.gain_per_s * std::abs(error), config_.min_speed_rad_s,
                               config_.max_speed_rad_s);
    speed = ramp(wanted, speed, dt_s);
    double out = speed;
    if (unit_max > 0.0) out = std::min(out, unit_max);
    return std::max(out, unit_min);
  };
  // An axis inside the deadband keeps its last tracking target and speed (it is at rest or
  // settling). After a sweep there is no such target: that axis stops where it is.
  const bool sweep_running = last_ && !last_from_tracking_;
  GazeCommand cmd;
  if (last_ && last_from_tracking_) {
    cmd = *last_;
  } else {
    cmd.pan_rad = clamp_pan(in.pan_rad);
    cmd.tilt_rad = clamp_tilt(in.tilt_rad);
    cmd.pan_speed_rad_s = last_ ? last_->pan_speed_rad_s
                                : std::max(config_.min_speed_rad_s, limits_.pan_speed_min_rad_s);
    cmd.tilt_speed_rad_s = last_ ? last_->tilt_speed_rad_s
                                 : std::max(config_.min_speed_rad_s, limits_.tilt_speed_min_rad_s);
  }
  if (pan_moves) {
    cmd.pan_rad = clamp_pan(aim[0]);
    cmd.pan_speed_rad_s =
        speed_for(e.pan_rad, pan_speed_, limits_.pan_speed_min_rad_s, limits_.pan_speed_max_rad_s);
  } else {
    pan_speed_ = 0.0;
  }
  if (tilt_moves) {
    cmd.tilt_rad = clamp_tilt(aim[1]);
    cmd.tilt_speed_rad_s = speed_for(e.tilt_rad, tilt_speed_, limits_.tilt_speed_min_rad_s,
                                     limits_.tilt_speed_max_rad_s);
  } else {
    tilt_speed_ = 0.0;
  }
  if (!pan_moves && !tilt_moves && !sweep_running) return std::nullopt;
  const auto out = emit(in, cmd);
  if (out) last_from_tracking_ = true;
  return out;
}

std::optional<GazeCommand> GazeController::sweeping(const GazeInput& in) {
  pan_speed_ = 0.0;
  tilt_speed_ = 0.0;
  if (sweep_direction_ == 0.0) sweep_direction_ = last_seen_side_;
  double edge = clamp_pan(sweep_direction_ * config_.sweep_half_width_rad);
  if (std::abs(in.pan_rad - edge) <= config_.deadband_rad) {
    sweep_direction_ = -sweep_direction_;
    edge = clamp_pan(sweep_direction_ * config_.sweep_half_width_rad);
  }
  GazeCommand cmd;
  cmd.pan_rad = edge;
  cmd.tilt_rad = clamp_tilt(config_.sweep_tilt_rad);
  cmd.pan_speed_rad_s = std::max(config_.sweep_speed_rad_s, limits_.pan_speed_min_rad_s);
  cmd.tilt_speed_rad_s = std::max(config_.sweep_speed_rad_s, limits_.tilt_speed_min_rad_s);
  const auto out = emit(in, cmd);
  if (out) last_from_tracking_ = false;
  return out;
}

std::optional<GazeCommand> GazeController::emit(const GazeInput& in, const GazeCommand& cmd) {
  if (last_) {
    const double since_s = static_cast<double>(in.t_ns - last_command_ns_) * 1e-9;
    if (since_s < config_.min_command_period_s) return std::nullopt;
    const bool same_targets =
        std::abs(cmd.pan_rad - last_->pan_rad) < config_.min_target_change_rad &&
        std::abs(cmd.tilt_rad - last_->tilt_rad) < config_.min_target_change_rad;
    const double speed_step = std::max(config_.min_speed_rad_s, 1e-3);
    const bool same_speeds = std::abs(cmd.pan_speed_rad_s - last_->pan_speed_rad_s) < speed_step &&
                             std::abs(cmd.tilt_speed_rad_s - last_->tilt_speed_rad_s) < speed_step;
    if (same_targets && same_speeds) return std::nullopt;
  }
  last_ = cmd;
  last_command_ns_ = in.t_ns;
  return cmd;
}

}  // namespace hmc::pipeline
