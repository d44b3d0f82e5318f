// The tracker's profiler: per-stage duration and capture-to-estimate latency distributions
// over the whole run and over the current status window, and the per-frame stage spans kept
// for the Chrome trace / Perfetto JSON (--trace).
// Units: host monotonic ns in, ms out. Stage spans come from core/stereo_frame.h StageTimes,
// where each stage writes its own fixed index (kStage*), so parallel stages never share one.
// Thread-safety: thread-compatible; the tracker calls it from its last, serial stage only.
// Memory: histograms are fixed arrays and the trace buffer is reserved at construction, so
// record() never allocates; frames beyond the trace capacity are counted, not kept.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include "core/stereo_frame.h"
#include "pipeline/runtime/percentiles.h"

namespace hmc::pipeline {

/// The stages of the tracker's graph, as indices into StageTimes::spans.
enum StageId : int {
  kStageSource = 0,
  kStagePreprocessL,
  kStagePreprocessR,
  kStageEdges,
  kStageSkinLeft,
  kStageSkin,
  kStageBlobs3D,
  kStagePerson,
  kStageColour,
  kStageProposals,
  kStageFilter,
  kStageAppearance,
  kStagePoseWriter,
  kStageOverlay,
  kStageGaze,
  kStageTruth,
  kStageCount
};
inline constexpr std::array<const char*, kStageCount> kStageNames{
    "source",      "preprocess_l", "preprocess_r", "cue_ed",    "skin_l", "cue_sd",
    "cue_3d",      "person",       "cue_c",        "proposals", "filter", "appearance",
    "pose_writer", "overlay",      "gaze",         "truth"};
static_assert(kStageCount <= StageTimes::kCapacity);

/// Thread id used in spans for threads outside the TBB arena (the capture thread).
inline constexpr uint32_t kSourceThreadId = 1000;

class Profiler {
 public:
  /// `trace_capacity_frames` frames are kept for write_trace (0: no trace).
  explicit Profiler(int trace_capacity_frames = 0);

  /// One finished frame: spans with stage == nullptr were not run and are skipped.
  void record(uint64_t seq, const StageTimes& stages, int64_t t_capture_ns, int64_t t_estimate_ns);

  const DurationHistogram& stage(int id) const { return stages_[id]; }
  const DurationHistogram& latency() const { return latency_; }
  const DurationHistogram& window_latency() const { return window_latency_; }
  int64_t window_frames() const { return window_latency_.count(); }
  void reset_window() { window_latency_.clear(); }

  /// Frames seen but not kept because the trace buffer was full.
  int64_t trace_overflow() const { return trace_overflow_; }
  /// Writes the kept frames as Chrome trace JSON: one complete slice per stage per frame on
  /// the thread that ran it, and a flow arrow through the stages of each frame. Throws
  /// std::runtime_error naming the file when it cannot be written.
  void write_trace(const std::filesystem::path& file) const;

 private:
  struct TraceFrame {
    uint64_t seq = 0;
    StageTimes stages;
  };

  std::array<DurationHistogram, kStageCount> stages_{};
  DurationHistogram latency_;
  DurationHistogram window_latency_;
  std::vector<TraceFrame> trace_;
  int64_t trace_overflow_ = 0;
};

}  // namespace hmc::pipeline
