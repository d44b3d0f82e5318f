// The track status: what the filter believes about the person, and what every later stage (the
// gaze, the outputs, the scoring) acts on. It is the one status type of the tracker; it becomes
// text only where it leaves the process (poses.jsonl, status.json, logs, the overlay's label).
// Header-only, so stages that need no filter (gaze, live view, eval) use it without linking pf.
// Thread-safety: constants and pure functions.
#pragma once

#include <array>
#include <string_view>

#include "core/config.h"

namespace hmc::pf {

/// searching: no lock yet (or never had one); tracking: locked on the person; lost: was
/// tracking and the evidence went away (the gaze may sweep, the outputs keep the last state).
enum class TrackStatus { kSearching, kTracking, kLost };

/// The names of the statuses in poses.jsonl, status.json and the config.
inline constexpr std::array<config::EnumName<TrackStatus>, 3> kTrackStatusNames{{
    {"searching", TrackStatus::kSearching},
    {"tracking", TrackStatus::kTracking},
    {"lost", TrackStatus::kLost},
}};

/// The name of `status` (static storage).
inline std::string_view track_status_name(TrackStatus status) {
  return config::enum_name(status, kTrackStatusNames);
}

}  // namespace hmc::pf
