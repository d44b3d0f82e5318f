// Host time. All timestamps in hmc are int64 nanoseconds; host times are CLOCK_MONOTONIC.
#pragma once

#include <chrono>
#include <cstdint>

namespace hmc {

/// Host monotonic time, ns. Thread-safe.
inline int64_t monotonic_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace hmc
