#include "drivers/ptu/position_history.h"

#include <algorithm>

namespace hmc::drivers {

AxisHistory::AxisHistory(int capacity) : ring_(static_cast<std::size_t>(std::max(capacity, 2))) {}

bool AxisHistory::push(int64_t t_ns, double value) {
  if (size_ > 0 && t_ns < newest_t_ns()) return false;
  ring_[head_] = {t_ns, value};
  head_ = (head_ + 1) % ring_.size();
  size_ = std::min(size_ + 1, ring_.size());
  return true;
}

int64_t AxisHistory::newest_t_ns() const { return size_ == 0 ? 0 : get(size_ - 1).t_ns; }
int64_t AxisHistory::oldest_t_ns() const { return size_ == 0 ? 0 : get(0).t_ns; }

std::optional<double> AxisHistory::at(int64_t t_ns) const {
  if (size_ == 0) return std::nullopt;
  if (t_ns <= get(0).t_ns) return get(0).value;
  if (t_ns >= get(size_ - 1).t_ns) return get(size_ - 1).value;
  // Binary search for the first entry later than t_ns.
  std::size_t lo = 0, hi = size_ - 1;  // get(lo).t <= t < get(hi).t
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (get(mid).t_ns <= t_ns) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const Entry& a = get(lo);
  const Entry& b = get(hi);
  if (b.t_ns == a.t_ns) return b.value;
  const double w = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return a.value + w * (b.value - a.value);
}

std::optional<PanTiltSample> PositionHistory::at(int64_t t_ns) const {
  const auto pan = pan_.at(t_ns);
  const auto tilt = tilt_.at(t_ns);
  if (!pan || !tilt) return std::nullopt;
  return PanTiltSample{t_ns, *pan, *tilt};
}

}  // namespace hmc::drivers
