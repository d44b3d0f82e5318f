// Maps a camera's device clock to host monotonic time, correcting offset and drift.
#pragma once

#include <array>
#include <cstdint>

namespace hmc::drivers {

/// Learns host = slope * device + offset from (device timestamp, host arrival time) samples.
/// Arrival is exposure plus a positive, jittery transport latency, so only the least-delayed
/// samples carry the clock relation: the offset is the lower envelope of a sliding window of
/// recent samples, and the drift is a least-squares fit through the least-delayed sample of
/// each epoch of kEpochNs (fitted once they span kMinDriftSpanNs; until then the clocks are
/// taken to tick at the same rate). Fixed-size storage; nothing allocates. Not thread-safe.
class DeviceClockMapper {
 public:
  static constexpr int kWindow = 128;
  static constexpr int kEpochs = 64;
  static constexpr int64_t kEpochNs = 2'000'000'000;
  static constexpr int64_t kMinDriftSpanNs = 6'000'000'000;
  /// Largest drift accepted between the clocks, parts per million (crystals: < 100 ppm).
  static constexpr double kMaxDriftPpm = 500.0;

  /// Adds a sample and returns the device time mapped to host monotonic time, ns.
  int64_t update(int64_t device_ns, int64_t host_arrival_ns);
  /// Maps a device time with the current model (identity offset before any sample), ns.
  int64_t map(int64_t device_ns) const;
  /// Forgets everything (after a camera is reopened its clock may have restarted).
  void reset();

  /// Estimated drift of host relative to device clock, ppm.
  double drift_ppm() const { return (slope_ - 1.0) * 1e6; }
  int samples() const { return count_; }

 private:
  void refit();

  struct Sample {
    double device = 0.0;  ///< device ns relative to origin_
    double host = 0.0;    ///< host ns relative to host_origin_
  };
  std::array<Sample, kWindow> samples_{};
  int count_ = 0;
  int next_ = 0;
  /// Per epoch, the sample with the smallest host - device (the least delayed).
  std::array<Sample, kEpochs> epochs_{};
  int epoch_count_ = 0;
  int epoch_current_ = 0;
  double epoch_start_ = 0.0;
  int64_t origin_ = 0;
  int64_t host_origin_ = 0;
  double slope_ = 1.0;
  double offset_ = 0.0;  ///< host - slope * device in the relative frames, ns
};

}  // namespace hmc::drivers
