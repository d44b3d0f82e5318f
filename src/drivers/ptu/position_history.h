// A short history of measured pan/tilt positions with host timestamps, interpolated to frame
// capture times. Each axis keeps its own timeline because the two axes are read one after the
// other. Storage is allocated once at construction; push and lookup do not allocate.
// Thread-compatible (FlirPtu guards it with its mutex).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "drivers/ptu/pan_tilt.h"

namespace hmc::drivers {

/// A ring of (time, value) pairs for one axis, times non-decreasing.
class AxisHistory {
 public:
  explicit AxisHistory(int capacity);

  /// Adds a measurement; one older than the newest is ignored (the clock is monotonic, so
  /// that only happens with a caller bug) and the return value says so.
  bool push(int64_t t_ns, double value);
  /// The value at `t_ns`: linear between the neighbouring measurements, held at the ends.
  std::optional<double> at(int64_t t_ns) const;
  std::size_t size() const { return size_; }
  int64_t newest_t_ns() const;
  int64_t oldest_t_ns() const;
  void clear() { size_ = 0; }

 private:
  struct Entry {
    int64_t t_ns;
    double value;
  };
  const Entry& get(std::size_t i) const {  // 0 = oldest
    return ring_[(head_ + ring_.size() - size_ + i) % ring_.size()];
  }
  std::vector<Entry> ring_;
  std::size_t head_ = 0;  ///< where the next entry goes
  std::size_t size_ = 0;
};

class PositionHistory {
 public:
  explicit PositionHistory(int capacity) : pan_(capacity), tilt_(capacity) {}
  void push_pan(int64_t t_ns, double pan_rad) { pan_.push(t_ns, pan_rad); }
  void push_tilt(int64_t t_ns, double tilt_rad) { tilt_.push(t_ns, tilt_rad); }
  /// Both axes at `t_ns`; empty until each axis has a measurement.
  std::optional<PanTiltSample> at(int64_t t_ns) const;
  void clear() {
    pan_.clear();
    tilt_.clear();
  }

 private:
  AxisHistory pan_;
  AxisHistory tilt_;
};

}  // namespace hmc::drivers
