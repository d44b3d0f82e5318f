// The tracker: one TBB flow graph from a StereoSource to the outputs (DESIGN.md "Data flow").
//
//   source thread -> FrameGate (every-frame: block; realtime: latest-wins, drops counted)
//     -> [sequencer] -> preprocess L || preprocess R -> join by ordinal -> [sequencer]
//     -> cue ed || cue sd || cue 3d -> join by ordinal -> [sequencer]
//     -> filter step (parallel likelihood inside; colour cue prepared here, see below)
//     -> pose writer || overlay || gaze || live view -> join by ordinal -> [sequencer]
//     -> finish (profiler, RMS, status line, slot back to the gate)
// All edges are declared in Tracker::build_graph(). Messages are pointers to FrameSlots, a
// fixed ring sized at start-up (FrameGate::slots_needed), so no stage allocates frame buffers
// per frame. Every stateful stage is a serial node fed in admission order (the sequencers),
// and the filter's random streams are keyed by seq, so --every-frame output is identical for
// a seed whatever the thread count. The colour cue's reference is learnt from the filter's
// estimate, so its per-frame stage runs inside the filter node rather than beside the others.
//
// A stage that throws marks its frame failed (logged, counted); the frame still flows to the
// end so its slot returns to the ring. The source thread is outside the TBB arena; `threads`
// bounds the arena's workers.
// Thread-safety: construct, run() and read results from one thread; stop() from any thread
// (or from a signal watcher).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "drivers/ptu/pan_tilt.h"
#include "drivers/recording/truth_csv.h"
#include "drivers/stereo_source.h"
#include "pipeline/runtime/run_summary.h"
#include "pipeline/tracker/tracker_config.h"

namespace hmc::pipeline {

/// What the command line adds to the config.
struct TrackerOptions {
  /// Output directory (poses.jsonl, summary.json); must exist.
  std::filesystem::path out_dir;
  /// Directory that relative config paths (the skin model) are taken from.
  std::filesystem::path config_dir;
  /// Chrome trace JSON file, or empty.
  std::filesystem::path trace_file;
  /// Overlay video file or PNG directory, or empty.
  std::filesystem::path overlay;
  /// udp://HOST:PORT, or empty.
  std::string publish_url;
  /// --http: the live view's address (pipeline/live_view/live_view.h: PORT means
  /// 127.0.0.1:PORT), or empty for none.
  std::string http_address;
  /// Names the input in the summary.
  std::string input_name;
  /// "every-frame", "realtime" or "live" for the summary.
  std::string mode_name;
  /// The pan-tilt unit the gaze stage steers (not owned, must outlive the tracker), or null.
  /// Gaze runs only with a unit and a calibrated PTU mount (rig.yaml `ptu`).
  drivers::PanTilt* pan_tilt = nullptr;
  /// Test hook run at the end of the filter stage (e.g. a deliberately slow stage); empty in
  /// production.
  std::function<void(uint64_t seq)> filter_hook;
};

class Tracker {
 public:
  /// Builds every stage and the graph. `truth` (may be null) scores the run. Throws
  /// config::ConfigError or std::runtime_error with an actionable message (bad config, skin
  /// model or face cascade missing, outputs not writable).
  Tracker(const TrackerConfig& config, std::unique_ptr<drivers::StereoSource> source,
          const TrackerOptions& options, const std::vector<drivers::TruthRow>* truth = nullptr);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  /// Runs to the end of the input, max_frames, or stop(); writes the outputs and returns the
  /// summary (also written as summary.json). Call once.
  RunSummary run();
  /// Ends the run soon: the source stops, frames in flight finish. Thread-safe.
  void stop();

  /// Gaze commands sent to the pan-tilt unit so far.
  uint64_t gaze_commands() const;

  /// Non-empty when the source failed unrecoverably (the run ended early because of it).
  const std::string& source_error() const { return source_error_; }

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  std::string source_error_;
};

}  // namespace hmc::pipeline
