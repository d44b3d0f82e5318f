// The gaze controller: turns the pan-tilt head so the tracked person's head stays near the
// image centre.
//
// Once per estimate it takes the estimated head centre in W, the pan/tilt measured at the
// frame's capture time and the tracker status, and may return a command for the unit: a
// position target per axis and the speed to move there at. Rules:
//   - tracking: aim the camera's optical axis at the head; an axis whose angular error is
//     inside the deadband is left alone; speed = gain * error, within [min, max] speed, and
//     the commanded speed changes by at most max_accel per second (smooth starts and stops);
//   - searching: hold (no command), so the detector sees a still image;
//   - lost: hold, or with sweep_when_lost sweep pan slowly between two edges (starting
//     towards where the head was last seen) at a fixed tilt; when tracking resumes, an axis
//     inside the deadband is stopped where it is rather than left sweeping;
//   - never more than one command per min_command_period_s, never a target closer than
//     limit_margin_rad to the unit's limits, and no command that would change nothing.
//
// Geometry: T_W_cam(pan, tilt) = T_W_base * Ry(pan) * Rx(tilt) * T_tilt_cam (model/calibration.h);
// the camera looks along +z of its frame (OpenCV: x right, y down). Positive pan turns towards
// +x (right in the image), positive tilt towards -y (up).
// Units: metres, radians, rad/s, host monotonic ns.
// Thread-safety: thread-compatible; call update() from one thread (or serialise the calls).
// Nothing allocates after construction.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <optional>

#include "core/config.h"
#include "drivers/ptu/pan_tilt.h"
#include "model/calibration.h"
#include "pf/core/track_status.h"

namespace hmc::pipeline {

struct GazeConfig {
  /// Half-width of the dead zone around the image centre, per axis, rad.
  double deadband_rad = 0.05;
  /// Speed commanded per radian of error, 1/s.
  double gain_per_s = 2.0;
  /// Lowest speed commanded for a move, rad/s (slower moves stall on a real unit).
  double min_speed_rad_s = 0.02;
  /// Highest speed commanded, rad/s.
  double max_speed_rad_s = 1.0;
  /// Highest change of the commanded speed, rad/s^2.
  double max_accel_rad_s2 = 4.0;
  /// Shortest time between two commands, s.
  double min_command_period_s = 0.1;
  /// Distance kept from the unit's position limits, rad.
  double limit_margin_rad = 0.02;
  /// Smallest change of a target worth sending, rad.
  double min_target_change_rad = 0.005;
  /// Sweep pan slowly while the person is lost (else hold).
  bool sweep_when_lost = false;
  /// Pan speed of the sweep, rad/s.
  double sweep_speed_rad_s = 0.15;
  /// The sweep runs between -sweep_half_width_rad and +sweep_half_width_rad of pan, rad.
  double sweep_half_width_rad = 0.8;
  /// Tilt held during the sweep, rad.
  double sweep_tilt_rad = 0.0;

  template <typename Archive>
  void serialize(Archive& a) {
    a("deadband_rad", deadband_rad, config::Range{0.0, 0.5});
    a("gain_per_s", gain_per_s, config::Range{0.01, 100.0});
    a("min_speed_rad_s", min_speed_rad_s, config::Range{0.0, 10.0});
    a("max_speed_rad_s", max_speed_rad_s, config::Range{0.001, 10.0});
    a("max_accel_rad_s2", max_accel_rad_s2, config::Range{0.001, 1000.0});
    a("min_command_period_s", min_command_period_s, config::Range{0.0, 10.0});
    a("limit_margin_rad", limit_margin_rad, config::Range{0.0, 1.0});
    a("min_target_change_rad", min_target_change_rad, config::Range{0.0, 0.5});
    a("sweep_when_lost", sweep_when_lost);
    a("sweep_speed_rad_s", sweep_speed_rad_s, config::Range{0.001, 10.0});
    a("sweep_half_width_rad", sweep_half_width_rad, config::Range{0.0, 3.2});
    a("sweep_tilt_rad", sweep_tilt_rad, config::Range{-1.6, 1.6});
  }
  /// Throws config::ConfigError naming the field when min_speed_rad_s > max_speed_rad_s or the
  /// sweep is faster than max_speed_rad_s.
  void validate() const;
};

struct GazeInput {
  int64_t t_ns = 0;  ///< capture time of the frame the estimate is for, host monotonic ns
  pf::TrackStatus status = pf::TrackStatus::kSearching;
  Eigen::Vector3d head_W = Eigen::Vector3d::Zero();  ///< head centre in W, m (tracking only)
  double pan_rad = 0.0;                              ///< pan at capture time, rad
  double tilt_rad = 0.0;                             ///< tilt at capture time, rad
};

/// A move for the unit: go to the targets at the speeds (send the speeds first).
struct GazeCommand {
  double pan_rad = 0.0;           ///< rad, within the limits less the margin
  double tilt_rad = 0.0;          ///< rad
  double pan_speed_rad_s = 0.0;   ///< rad/s, > 0
  double tilt_speed_rad_s = 0.0;  ///< rad/s, > 0
};

/// Angular offset of a point from the optical axis, as pan and tilt would correct it, rad.
struct GazeError {
  double pan_rad = 0.0;   ///< positive: the point is right of the image centre
  double tilt_rad = 0.0;  ///< positive: the point is above the image centre
};

/// Offset of `p_W` from the optical axis with the head at (pan, tilt).
GazeError gaze_error(const model::PtuMount& mount, const Eigen::Vector3d& p_W, double pan_rad,
                     double tilt_rad);

/// Pan and tilt that put `p_W` on the optical axis, found from (pan, tilt) by fixed-point
/// iteration (exact for a camera on the rotation axes, a few iterations with an offset).
/// Returns {pan, tilt} in rad, pan in [-pi, pi], not limited.
std::array<double, 2> gaze_aim(const model::PtuMount& mount, const Eigen::Vector3d& p_W,
                               double pan_rad, double tilt_rad);

class GazeController {
 public:
  /// Throws config::ConfigError for an invalid config, std::invalid_argument when the limits
  /// leave no room inside the margin.
  GazeController(const GazeConfig& config, const model::PtuMount& mount,
                 const drivers::PanTiltLimits& limits);

  /// One estimate in; a command out when one is due.
  std::optional<GazeCommand> update(const GazeInput& input);

  /// Forgets the commanded state (e.g. after the unit was reset or reconnected).
  void reset();

  const GazeConfig& config() const { return config_; }
  /// The last command returned, if any.
  const std::optional<GazeCommand>& last_command() const { return last_; }

 private:
  std::optional<GazeCommand> tracking(const GazeInput& in, double dt_s);
  std::optional<GazeCommand> sweeping(const GazeInput& in);
  std::optional<GazeCommand> emit(const GazeInput& in, const GazeCommand& cmd);
  double clamp_pan(double pan_rad) const;
  double clamp_tilt(double tilt_rad) const;
  double ramp(double wanted, double previous, double dt_s) const;

  const GazeConfig config_;
  const model::PtuMount mount_;
  const drivers::PanTiltLimits limits_;

  std::optional<GazeCommand> last_;
  bool last_from_tracking_ = true;  ///< false: last_ is a sweep still running
  int64_t last_command_ns_ = 0;
  /// Commanded speeds now; 0 for an axis at rest (inside the deadband), rad/s.
  double pan_speed_ = 0.0;
  double tilt_speed_ = 0.0;
  int64_t last_update_ns_ = 0;
  bool have_update_ = false;
  /// Side the head was last seen on (+1 right, -1 left), where a sweep starts.
  double last_seen_side_ = 1.0;
  double sweep_direction_ = 0.0;  ///< 0: not sweeping
};

}  // namespace hmc::pipeline
