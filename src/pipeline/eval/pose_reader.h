// Reads poses.jsonl back: the one reader of the tracker's pose output (the format is
// pipeline/tracker/pose_output.h's), for the oracle, the live-run scoring and hmc-eval.
// Units: ns, metres and radians in W; a null number (non-finite when written) reads as NaN.
// Thread-safety: a plain function.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "model/body_model.h"
#include "model/state.h"
#include "pf/core/track_status.h"

namespace hmc::pipeline {

/// One line of poses.jsonl; fields the line does not have keep these defaults.
struct PoseLine {
  int line = 0;  ///< line number in the file, from 1 (for the caller's own messages)
  uint64_t seq = 0;
  int64_t t_device_ns = 0;
  pf::TrackStatus status = pf::TrackStatus::kSearching;
  model::State state = model::State::Zero();
  /// Estimated joints in W in model::kJointNames order, m (NaN: written as null).
  std::array<Eigen::Vector3d, model::kJointCount> joints{};
};

/// The fields a line must have; `seq` always is. Every present field is checked either way.
/// The defaults are everything hmc-track writes; the oracle also reads older files without a
/// status (read as searching) and files written by hand with a state only.
struct PoseFields {
  bool t_device_ns = true;
  bool status = true;
  bool state = true;
  bool joints = true;
};

/// Every pose of `file`, in file order; blank lines are skipped. Throws std::runtime_error
/// "FILE:LINE: ..." naming the field for a line that is not a JSON object (a truncated line),
/// misses a required field, or has a field of the wrong type or size or an unknown status;
/// read_file's message (core/files.h) when it cannot be read.
std::vector<PoseLine> read_poses(const std::filesystem::path& file,
                                 const PoseFields& required = {});

}  // namespace hmc::pipeline
