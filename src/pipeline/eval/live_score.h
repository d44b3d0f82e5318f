// Scores a live run against the ground truth of the recording the fake rig served.
//
// A live run has no truth of its own: hmc-fake-rig serves a synthetic recording and logs, per
// fill, the host time, the recording frame it sent and the head's angles in that view
// (--served-log). Each pose of the run (poses.jsonl) is matched to the left camera's fill
// nearest its frame time (`t_device_ns`, the left frame's device time on the host clock) and
// scored against that recording frame's truth.csv joints, as a replay would be. "Head in view"
// projects the true head into the served left camera at the logged angles, for every fill the
// run spans, so it measures the gaze loop whatever the tracker believed.
// Units: metres and radians in W, ns. Thread-safety: plain functions.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "model/calibration.h"
#include "pipeline/runtime/joint_rms.h"

namespace hmc::pipeline {

/// One line of hmc-fake-rig's --served-log.
struct ServedFill {
  int64_t t_mono_ns = 0;  ///< host monotonic time of the fill, ns
  int camera = 0;         ///< 0 left, 1 right
  uint64_t frame = 0;     ///< fills since streaming started
  std::size_t index = 0;  ///< recording frame served (row of frames.csv)
  int64_t t_device_ns = 0;
  double pan_rad = 0.0;  ///< head angles of the view sent, rad
  double tilt_rad = 0.0;
};

/// Reads a served log; throws std::runtime_error naming the file and line when malformed.
std::vector<ServedFill> read_served_log(const std::filesystem::path& file);

struct LiveScoreOptions {
  /// Largest gap between a pose's frame time and the fill it is matched to, ns (under half
  /// the frame period, so a pose is never scored against the neighbouring frame).
  int64_t match_tolerance_ns = 12'000'000;
  /// Poses scored: only those with status "tracking" (like the replay's RMS after the lock).
  bool tracking_only = true;
};

struct LiveScore {
  int64_t poses = 0;     ///< lines of poses.jsonl
  int64_t matched = 0;   ///< poses matched to a served left fill
  int64_t tracking = 0;  ///< matched poses with status "tracking"
  RmsReport rms;         ///< scored poses against the served frames' truth
  /// The recording frames (rows of frames.csv) the matched poses were tracked on, in pose
  /// order: what a replay of the same frames would see.
  std::vector<std::size_t> frames;
  int64_t fills = 0;         ///< left fills within the run (first to last pose)
  int64_t head_in_view = 0;  ///< of those, fills whose true head projects inside the image
  double in_view_fraction() const {
    return fills > 0 ? static_cast<double>(head_in_view) / static_cast<double>(fills) : 0.0;
  }
};

/// Scores `poses_jsonl` of a live run against `recording` (its frames.csv and truth.csv) via
/// the fake rig's `served_log`; `served` is the calibration the rig served (the rig.yaml the
/// run used: cameras and PTU mount). Throws std::runtime_error naming the file for unreadable
/// input or a recording without truth.csv.
LiveScore score_live_run(const std::filesystem::path& recording,
                         const std::filesystem::path& served_log,
                         const std::filesystem::path& poses_jsonl,
                         const model::StereoCalibration& served,
                         const LiveScoreOptions& options = {});

/// Whether the point `p_W` projects inside the left camera's image of `served` with the head
/// at these angles (pinhole, no distortion; in front of the camera).
bool in_left_view(const model::StereoCalibration& served, const Eigen::Vector3d& p_W,
                  double pan_rad, double tilt_rad);

}  // namespace hmc::pipeline
