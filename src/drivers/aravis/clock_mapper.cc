#include "drivers/aravis/clock_mapper.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hmc::drivers {

int64_t DeviceClockMapper::update(int64_t device_ns, int64_t host_arrival_ns) {
  if (count_ == 0) {
    origin_ = device_ns;
    host_origin_ = host_arrival_ns;
  }
  const Sample s{static_cast<double>(device_ns - origin_),
                 static_cast<double>(host_arrival_ns - host_origin_)};
  samples_[next_] = s;
  next_ = (next_ + 1) % kWindow;
  count_ = std::min(count_ + 1, kWindow);

  if (epoch_count_ == 0 || s.device - epoch_start_ >= static_cast<double>(kEpochNs)) {
    epoch_current_ = epoch_count_ == 0 ? 0 : (epoch_current_ + 1) % kEpochs;
    epoch_count_ = std::min(epoch_count_ + 1, kEpochs);
    epochs_[epoch_current_] = s;
    epoch_start_ = s.device;
  } else {
    Sample& best = epochs_[epoch_current_];
    if (s.host - s.device < best.host - best.device) best = s;
  }
  refit();
  return map(device_ns);
}

int64_t DeviceClockMapper::map(int64_t device_ns) const {
  if (count_ == 0) return device_ns;
  const double d = static_cast<double>(device_ns - origin_);
  return host_origin_ + static_cast<int64_t>(std::llround(slope_ * d + offset_));
}

void DeviceClockMapper::reset() {
  count_ = 0;
  next_ = 0;
  epoch_count_ = 0;
  epoch_current_ = 0;
  epoch_start_ = 0.0;
  slope_ = 1.0;
  offset_ = 0.0;
}

void DeviceClockMapper::refit() {
  double slope = 1.0;
  if (epoch_count_ >= 3) {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    double md = 0.0, mx = 0.0;
    for (int i = 0; i < epoch_count_; ++i) {
      lo = std::min(lo, epochs_[i].device);
      hi = std::max(hi, epochs_[i].device);
      md += epochs_[i].device;
      mx += epochs_[i].host - epochs_[i].device;
    }
    if (hi - lo >= static_cast<double>(kMinDriftSpanNs)) {
      md /= epoch_count_;
      mx /= epoch_count_;
      double sdd = 0.0, sdx = 0.0;
      for (int i = 0; i < epoch_count_; ++i) {
        const double dd = epochs_[i].device - md;
        sdd += dd * dd;
        sdx += dd * (epochs_[i].host - epochs_[i].device - mx);
      }
      const double limit = kMaxDriftPpm * 1e-6;
      if (sdd > 0.0) slope = 1.0 + std::clamp(sdx / sdd, -limit, limit);
    }
  }
  double lowest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < count_; ++i) {
    lowest = std::min(lowest, samples_[i].host - slope * samples_[i].device);
  }
  slope_ = slope;
  offset_ = lowest;
}

}  // namespace hmc::drivers
