// Where stereo frames come from: live cameras (AravisStereo) or a recording (ReplaySource).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/stereo_frame.h"
#include "model/calibration.h"

namespace hmc::drivers {

/// Counters a source keeps; all monotonic over the source's life.
struct SourceStats {
  uint64_t frames_out = 0;      ///< frames returned by next()
  uint64_t frames_dropped = 0;  ///< frames lost inside the source (unpaired, incomplete, bad)
  uint64_t frames_damaged = 0;  ///< frames skipped because an image was unreadable
  uint64_t reconnects = 0;      ///< times a vanished device was reopened
  std::string detail;           ///< free-form per-device statistics for the final table
};

/// A producer of synchronised stereo frames. Not thread-safe: one consumer thread calls
/// next(); stats() may be called from the same thread.
class StereoSource {
 public:
  virtual ~StereoSource() = default;
  /// Blocks until the next frame is available and fills `out` (reusing its buffers where the
  /// sizes match). Returns false at the end of a finite stream. Recoverable device problems
  /// are logged and counted, not thrown; unrecoverable ones throw std::runtime_error.
  virtual bool next(StereoFrame& out) = 0;
  /// Asks a blocking next() to return false soon (from any thread).
  virtual void stop() = 0;
  virtual SourceStats stats() const = 0;
  /// The calibration of the cameras that produce the frames.
  virtual const model::StereoCalibration& calibration() const = 0;
};

}  // namespace hmc::drivers
