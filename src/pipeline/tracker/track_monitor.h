// The track monitor (issue 26, items 5 and 7): the one place the track's status is decided. Its
// lock test (pf::LockTest) locks and loses the track by the filter's likelihood statistics, and
// gives the filter its status for each step; but a likelihood fed by skin colour can be
// confident about a skin-coloured wall. So the monitor also asks whether the estimate stands on
// a person: the colour-free person detector (cues/person) says where person-sized foreground
// regions are in depth; an estimate whose upper body (head, shoulders, chest) is not on one of
// them, while one is seen, for `off_person_frames` consecutive tracking frames is declared lost,
// so the filter searches again; a searching filter is offered the body under each region's
// head. Frames: C is the rectified left camera of the frame, W the robot frame; metres.
// Thread-safety: thread-compatible (the filter node calls it, one frame at a time).
#pragma once

#include <array>
#include <optional>

#include "core/config.h"
#include "cues/person/person_detector.h"
#include "model/body_model.h"
#include "pf/core/lock_test.h"

namespace hmc::pipeline {

struct TrackMonitorConfig {
  /// The lock test on the filter's likelihood statistics.
  pf::LockTestConfig likelihood;
  /// Judge the estimate against the person regions of the depth map; off leaves the status to
  /// the lock test alone.
  bool enabled = true;
  /// Consecutive tracking frames whose upper body is on no person region before the track is
  /// declared lost, frames.
  int off_person_frames = 5;
  /// Depth tolerance of a body point against a region's depth, m.
  double depth_tolerance_m = 0.3;
  /// Least detector score for a region to count as a person (0..1 without the face bonus).
  double min_person_score = 0.4;
  /// Share of the upper-body points in view that must lie on one region, fraction.
  double min_on_share = 0.5;
  /// While searching or lost, propose the body under the best regions' faces, count (0: none).
  int max_person_proposals = 2;
  /// How far the face (where a head proposal puts the face skin) lies below the region's top, m.
  double face_below_top_m = 0.12;

  template <typename Archive>
  void serialize(Archive& a) {
    a("likelihood", likelihood);
    a("enabled", enabled);
    a("off_person_frames", off_person_frames, config::Range{1, 1000});
    a("depth_tolerance_m", depth_tolerance_m, config::Range{0.01, 5.0});
    a("min_person_score", min_person_score, config::Range{0.0, 2.0});
    a("min_on_share", min_on_share, config::Range{0.0, 1.0});
    a("max_person_proposals", max_person_proposals, config::Range{0, 8});
    a("face_below_top_m", face_below_top_m, config::Range{0.0, 0.5});
  }
};

/// What the monitor made of one frame.
enum class PersonVerdict {
  kUnknown,    ///< too few body points in view, no depth map, or no person region found
  kOnPerson,   ///< the upper body lies on a person region
  kOffPerson,  ///< it does not
};

class TrackMonitor {
 public:
  /// Throws config::ConfigError for an invalid config.
  explicit TrackMonitor(const TrackMonitorConfig& config)
      : config_(config), lock_(config.likelihood) {}

  /// The track's status: what the next filter step and the outputs act on.
  pf::TrackStatus status() const { return lock_.status(); }
  /// Judges the estimate of the filter step just taken by its likelihood statistics (lock,
  /// keep, lose); returns the status after it.
  pf::TrackStatus update_likelihood(const pf::Estimate& e) { return lock_.update(e); }

  /// Judges the estimate's joints (W) against `person`, with T_C_W the frame's camera pose.
  /// On a person, `on_candidate` (when given) is set to the index of the candidate it is on.
  PersonVerdict judge(const cues::PersonMeasurement& person,
                      const std::array<Eigen::Vector3d, model::kJointCount>& joints_W,
                      const Eigen::Isometry3d& T_C_W, int* on_candidate = nullptr) const;

  /// Counts the person verdicts of a tracking track; after `off_person_frames` off-person ones
  /// the track is lost (status() says so, the count starts again) and this returns true.
  /// Frames not tracking reset the count.
  bool update_person(PersonVerdict verdict);

  /// Consecutive off-person tracking frames so far.
  int off_frames() const { return off_frames_; }
  const TrackMonitorConfig& config() const { return config_; }

 private:
  TrackMonitorConfig config_;
  pf::LockTest lock_;
  int off_frames_ = 0;
};

/// Where the face of the person region `candidate` is expected, W: `config.face_below_top_m`
/// below the region's top, with T_W_C the frame's camera pose.
Eigen::Vector3d face_of(const cues::PersonCandidate& candidate, const TrackMonitorConfig& config,
                        const Eigen::Isometry3d& T_W_C);

}  // namespace hmc::pipeline
