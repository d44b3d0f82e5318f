// RecordingSource: a StereoSource decorator that writes every frame passing through it to a
// recording directory (DESIGN.md "Recording format"; hmc-track --record DIR), so a robot
// session can be replayed on a desk. Frames keep their seq, timestamps and pan/tilt as the
// wrapped source (and any decorator inside it, e.g. PanTiltStampedSource) delivered them.
//
// Off the hot path: next() deep-copies the frame into one of `queue_frames` preallocated
// slots (buffers reused once sized: no allocation per frame) and returns; a writer thread
// encodes PNGs and rows through Recorder. When every slot is taken — the disk or the encoder
// is slower than the cameras — `block_when_full` false (live) skips recording that frame and
// counts it (the tracker still gets it); true (replay, every frame) waits for a free slot so
// the recording is complete. A write error stops recording (logged, counted), never the run.
// Closing (close() or the destructor) writes what is queued, then closes the files.
//
// Thread-safety: as StereoSource (one consumer thread for next()/stats(); stop() from any
// thread). The writer thread is internal.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/config.h"
#include "drivers/recording/recorder.h"
#include "drivers/stereo_source.h"

namespace hmc::drivers {

struct RecordingSourceConfig {
  /// Frames buffered between the source and the writer thread (count).
  int queue_frames = 16;
  /// When the buffer is full: wait for the writer (true) or skip recording the frame (false).
  bool block_when_full = false;
  /// PNG settings of the recording.
  RecorderConfig recorder;

  template <typename Archive>
  void serialize(Archive& a) {
    a("queue_frames", queue_frames, config::Range{1, 1024});
    a("block_when_full", block_when_full);
    a("recorder", recorder);
  }
};

/// Counters of the recording side.
struct RecordingStats {
  uint64_t frames_recorded = 0;  ///< written to disk
  uint64_t frames_skipped = 0;   ///< not recorded: buffer full, or recording stopped by an error
  std::string error;             ///< the write error that stopped recording, if any
};

class RecordingSource final : public StereoSource {
 public:
  /// Creates the recording in `dir` (must not hold one already: Recorder throws
  /// std::runtime_error naming the directory) with the wrapped source's calibration, and
  /// starts the writer thread.
  RecordingSource(std::unique_ptr<StereoSource> inner, const std::filesystem::path& dir,
                  const RecordingSourceConfig& config = {});
  ~RecordingSource() override;
  RecordingSource(const RecordingSource&) = delete;
  RecordingSource& operator=(const RecordingSource&) = delete;

  bool next(StereoFrame& out) override;
  void stop() override { inner_->stop(); }
  /// The wrapped source's stats, with the recording's counters appended to detail.
  SourceStats stats() const override;
  const model::StereoCalibration& calibration() const override { return inner_->calibration(); }

  /// Writes the queued frames, then closes the recording (idempotent). Call from the consumer
  /// thread after the last next().
  void close();
  RecordingStats recording_stats() const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  void run();

  std::unique_ptr<StereoSource> inner_;
  std::filesystem::path dir_;
  RecordingSourceConfig config_;
  Recorder recorder_;

  mutable std::mutex mutex_;
  std::condition_variable wake_writer_;
  std::condition_variable slot_free_;
  std::vector<StereoFrame> slots_;  ///< ring of deep copies
  std::size_t head_ = 0;            ///< next slot to write
  std::size_t count_ = 0;           ///< slots holding a frame
  bool closing_ = false;
  bool failed_ = false;
  RecordingStats stats_;
  std::thread writer_;
};

}  // namespace hmc::drivers
