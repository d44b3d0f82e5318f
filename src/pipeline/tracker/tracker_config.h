// The tracker's one config struct (docs/config.md), aggregating each module's config
// under its own key, and the pipeline's own sections `run` and `init`. Loaded strictly
// (config::load): an unknown key is an error naming the key and the file.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/logging.h"
#include "cues/combined/cues_config.h"
#include "cues/person/person_detector.h"
#include "drivers/recording/replay_source.h"
#include "model/body_model.h"
#include "model/projector.h"
#include "pf/filters/filter_config.h"
#include "pipeline/gaze/gaze_controller.h"
#include "pipeline/tracker/pose_refiner.h"
#include "pipeline/tracker/track_monitor.h"

namespace hmc::pipeline {

/// How frames are admitted: every frame (replay default, deterministic) or latest-wins
/// (live cameras and paced replay).
enum class RunMode { kEveryFrame, kRealtime };
inline constexpr std::array<config::EnumName<RunMode>, 2> kRunModeNames{{
    {"every-frame", RunMode::kEveryFrame},
    {"realtime", RunMode::kRealtime},
}};

struct RunConfig {
  /// every-frame (nothing drops, deterministic) or realtime (latest-wins gate, drops counted).
  RunMode mode = RunMode::kEveryFrame;
  /// Processing (rectified, resized) image width, px.
  int processing_width = 320;
  /// Processing image height, px.
  int processing_height = 240;
  /// TBB worker threads running the graph and the parallel likelihood; 0 uses every core.
  int threads = 0;
  /// Frames inside the graph at once (pipelining depth), frames.
  int max_in_flight = 2;
  /// Stop after this many source frames; 0 runs to the end of the input, frames.
  int max_frames = 0;
  /// Period of the status line in the log, s.
  double status_period_s = 1.0;
  /// Frames kept for --trace (later frames are counted, not traced), frames.
  int trace_max_frames = 20000;

  template <typename Archive>
  void serialize(Archive& a) {
    a("mode", mode, kRunModeNames);
    a("processing_width", processing_width, config::Range{16, 8192});
    a("processing_height", processing_height, config::Range{16, 8192});
    a("threads", threads, config::Range{0, 256});
    a("max_in_flight", max_in_flight, config::Range{1, 16});
    a("max_frames", max_frames, config::Range{0, 1e9});
    a("status_period_s", status_period_s, config::Range{0.05, 3600.0});
    a("trace_max_frames", trace_max_frames, config::Range{0, 1e7});
  }
};

/// Where the filter starts and how detections re-initialise it.
struct InitConfig {
  /// Distance of the prior's person (standing, facing the rig) along the optical axis, m.
  double prior_distance_m = 2.5;
  /// Standard deviation of the prior's pelvis position in W, x y z, m.
  std::array<double, 3> prior_position_spread_m{0.4, 0.2, 0.6};
  /// Standard deviation of the prior's angles, rad.
  double prior_angle_spread_rad = 0.4;
  /// Propose states from the triangulated head blob (cue 3d stage) while searching or lost.
  bool use_detections = true;
  /// Largest number of head candidates (largest skin blobs of head size first) proposed under
  /// while searching or lost, so a skin-coloured object larger than the face cannot hide the
  /// person's head from the search, count.
  int max_head_proposals = 3;
  /// Standard deviation of a proposal's pelvis position around the detected head, m.
  double proposal_position_spread_m = 0.08;
  /// Standard deviation of a proposal's torso yaw, rad.
  double proposal_yaw_spread_rad = 0.3;
  /// Standard deviation of a proposal's torso pitch and roll, rad.
  double proposal_lean_spread_rad = 0.1;
  /// Standard deviation of a proposal's arm angles, rad.
  double proposal_arm_spread_rad = 0.8;
  /// While tracking, propose each arm reaching each plausible 3D skin blob (inverse kinematics
  /// from the last estimate's torso), so an arm parked on the wrong side of the body can jump
  /// back onto its hand; filter.tracking_proposal_share sets how many particles try them.
  bool hand_proposals = true;
  /// Standard deviation of a hand proposal's arm angles around the reaching arm, rad.
  double hand_proposal_spread_rad = 0.1;
  /// A blob is proposed for an arm only if its inverse kinematics gets the hand this close, m.
  double hand_proposal_max_miss_m = 0.08;
  /// While tracking, also propose the torso pitched by each of these from the last estimate,
  /// the pelvis moved so the head stays put (0 entries are skipped), rad. Bending over moves
  /// the pelvis and the lean together; the random walk, one component at a time, lowers the
  /// upright pelvis instead.
  std::array<double, 4> lean_proposals_rad{-0.3, 0.3, 0.6, 0.0};
  /// Standard deviation of a lean proposal's pitch, rad.
  double lean_proposal_spread_rad = 0.1;
  /// A lean proposal also re-reaches both arms: onto the pair of hand blobs they reach best,
  /// or else back to the last estimate's hands. Arm angles are in the torso's frame, so a lean
  /// alone swings both arms with the torso, and the partition that weighs the arms threw the
  /// leaning particles away (object manipulation's bend lagged far behind), true/false.
  bool lean_keeps_hands = true;
  /// While tracking, also propose the torso turned to the mirror image of its yaw about the
  /// line of sight, and turned to face the camera, the head kept in place and the arms
  /// re-reaching the hand blobs (the pair of blobs that both arms reach best). A body turned
  /// either way shows nearly the same silhouette and the 12 cm baseline barely sees the
  /// shoulders' depth, so a torso locked at the wrong sign of yaw, with its arms crossed to
  /// the other side's hands, has no downhill path back through the random walk.
  bool turn_proposals = true;
  /// Standard deviation of a turn proposal's yaw, rad.
  double turn_proposal_spread_rad = 0.1;
  /// No turn proposal while the torso is within this of facing the camera, rad.
  double turn_proposal_min_rad = 0.2;
  /// While tracking, also propose both arms at once on the pair of distinct hand blobs they
  /// reach best (model::reach_arm_pair): arms crossed onto each other's hands cannot uncross
  /// one at a time, since halfway both hands are on one blob.
  bool pair_proposal = true;

  template <typename Archive>
  void serialize(Archive& a) {
    a("prior_distance_m", prior_distance_m, config::Range{0.3, 20.0});
    a("prior_position_spread_m", prior_position_spread_m, config::Range{0.0, 10.0});
    a("prior_angle_spread_rad", prior_angle_spread_rad, config::Range{0.0, 3.2});
    a("use_detections", use_detections);
    a("max_head_proposals", max_head_proposals, config::Range{1, 16});
    a("proposal_position_spread_m", proposal_position_spread_m, config::Range{0.0, 2.0});
    a("proposal_yaw_spread_rad", proposal_yaw_spread_rad, config::Range{0.0, 3.2});
    a("proposal_lean_spread_rad", proposal_lean_spread_rad, config::Range{0.0, 3.2});
    a("proposal_arm_spread_rad", proposal_arm_spread_rad, config::Range{0.0, 3.2});
    a("hand_proposals", hand_proposals);
    a("hand_proposal_spread_rad", hand_proposal_spread_rad, config::Range{0.0, 3.2});
    a("hand_proposal_max_miss_m", hand_proposal_max_miss_m, config::Range{0.0, 2.0});
    a("lean_proposals_rad", lean_proposals_rad, config::Range{-3.2, 3.2});
    a("lean_proposal_spread_rad", lean_proposal_spread_rad, config::Range{0.0, 3.2});
    a("lean_keeps_hands", lean_keeps_hands);
    a("turn_proposals", turn_proposals);
    a("turn_proposal_spread_rad", turn_proposal_spread_rad, config::Range{0.0, 3.2});
    a("turn_proposal_min_rad", turn_proposal_min_rad, config::Range{0.0, 3.2});
    a("pair_proposal", pair_proposal);
  }
};

struct TrackerConfig {
  /// How frames are admitted, the processing image size, the threads and the pipelining.
  RunConfig run;
  InitConfig init;
  /// The log: level, file and its rotation (core/logging.h).
  LogConfig log;
  model::BodyModelConfig body;
  /// How the body model is projected into the cameras (contour samples, hidden parts, which
  /// parts can show skin).
  model::ProjectorConfig projector;
  /// The cues the likelihood combines, and each cue's settings.
  cues::CuesConfig cues;
  /// The particle filter: strategy, particles, random walk, priors, when it locks and is lost.
  pf::FilterConfig filter;
  /// Replay of a recording (--replay).
  drivers::ReplayConfig replay;
  /// The gaze stage: how the pan-tilt unit is steered to keep the person centred.
  GazeConfig gaze;
  /// The colour-free person detector on cue 3d's disparity map (cues/person).
  cues::PersonDetectorConfig person;
  /// Whether the estimate stands on a person (track_monitor.h).
  TrackMonitorConfig monitor;
  /// The estimate refined against the person's shape in depth (pose_refiner.h).
  PoseRefinerConfig refine;

  template <typename Archive>
  void serialize(Archive& a) {
    a("run", run);
    a("init", init);
    a("log", log);
    a("body", body);
    a("projector", projector);
    a("cues", cues);
    a("filter", filter);
    a("replay", replay);
    a("gaze", gaze);
    a("person", person);
    a("monitor", monitor);
    a("refine", refine);
  }
};

/// Loads `file` (if not empty) over the defaults, then the `--set key.path=value` overrides.
/// Throws config::ConfigError naming the file and key.
TrackerConfig load_tracker_config(const std::filesystem::path& file,
                                  const std::vector<std::string>& sets = {});

}  // namespace hmc::pipeline
