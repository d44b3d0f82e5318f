// The end-of-run summary: summary.json (schema in DESIGN.md "Outputs", keys below) and the
// final table printed by hmc-track.
//
// summary.json keys: frames_in, frames_processed, frames_dropped, frames_failed,
// frames_damaged, wall_s, fps, latency_ms {p50, p95, p99, max}, stages_ms {<stage>: {p50, p95,
// p99, count}}, filter, particles, cues, threads, seed, mode, input, interrupted, and rms
// (null without truth.csv) {frames, mean_m, x_m, y_m, z_m, joints {<joint>: {rms_m, x_m, y_m,
// z_m, frames}}}.
// Units: ms for times, metres for errors, frames per second for fps.
// Thread-safety: reentrant functions.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/runtime/joint_rms.h"
#include "pipeline/runtime/profiler.h"

namespace hmc::pipeline {

struct Percentiles {
  double p50_ms = 0.0;
  double p95_ms = 0.0;
  double p99_ms = 0.0;
  double max_ms = 0.0;
  int64_t count = 0;
  static Percentiles of(const DurationHistogram& h);
};

struct StageSummary {
  std::string name;
  Percentiles ms;
};

struct RunSummary {
  uint64_t frames_in = 0;         ///< frames the source delivered
  uint64_t frames_processed = 0;  ///< frames with an estimate
  uint64_t frames_dropped = 0;    ///< stale frames the real-time gate dropped
  uint64_t frames_failed = 0;     ///< frames a stage rejected (logged, skipped)
  uint64_t frames_damaged = 0;    ///< frames the source skipped (unreadable images)
  double wall_s = 0.0;            ///< first capture to last estimate, s
  double fps = 0.0;               ///< frames_processed / wall_s, 1/s
  Percentiles latency;            ///< capture to estimate
  std::vector<StageSummary> stages;
  std::string filter;
  int particles = 0;
  std::string cues;
  int threads = 0;
  uint64_t seed = 0;
  std::string mode;          ///< "every-frame", "realtime" or "live"
  std::string input;         ///< recording directory or rig file
  bool interrupted = false;  ///< ended by SIGINT/SIGTERM
  std::optional<RmsReport> rms;
};

/// Fills `stages` from the profiler's histograms (stages that never ran are left out).
void fill_stages(const Profiler& profiler, RunSummary& summary);

nlohmann::json to_json(const RunSummary& summary);
/// The final table, plain text, one figure per line, ready for a terminal.
std::string format_table(const RunSummary& summary);
/// Writes summary.json. Throws std::runtime_error naming the file when it cannot be written.
void write_summary(const RunSummary& summary, const std::filesystem::path& file);

}  // namespace hmc::pipeline
