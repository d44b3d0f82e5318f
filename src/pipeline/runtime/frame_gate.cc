#include "pipeline/runtime/frame_gate.h"

#include <stdexcept>
#include <string>

namespace hmc::pipeline {

FrameGate::FrameGate(GatePolicy policy, int slots, int max_in_flight)
    : policy_(policy), max_in_flight_(max_in_flight) {
  if (max_in_flight < 1) throw std::invalid_argument("FrameGate: max_in_flight must be >= 1");
  if (slots < slots_needed(policy, max_in_flight)) {
    throw std::invalid_argument("FrameGate: " + std::to_string(slots) + " slots are too few for " +
                                std::to_string(max_in_flight) + " frames in flight; need " +
                                std::to_string(slots_needed(policy, max_in_flight)));
  }
  free_.reserve(slots);
  for (int s = slots - 1; s >= 0; --s) free_.push_back(s);
}

std::optional<int> FrameGate::acquire() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return closed_ || !free_.empty(); });
  if (closed_) return std::nullopt;
  const int slot = free_.back();
  free_.pop_back();
  return slot;
}

void FrameGate::release_unused(int slot) {
  {
    std::lock_guard lock(mutex_);
    free_.push_back(slot);
  }
  changed_.notify_all();
}

Admission FrameGate::admit_locked(int slot) {
  ++stats_.admitted;
  return Admission{slot, next_ordinal_++};
}

std::optional<Admission> FrameGate::offer(int slot) {
  std::unique_lock lock(mutex_);
  ++stats_.offered;
  if (policy_ == GatePolicy::kBlock) {
    changed_.wait(lock, [&] { return closed_ || in_flight_ < max_in_flight_; });
  }
  if (closed_) {
    free_.push_back(slot);
    lock.unlock();
    changed_.notify_all();
    return std::nullopt;
  }
  if (in_flight_ < max_in_flight_) {
    ++in_flight_;
    return admit_locked(slot);
  }
  // Latest-wins with the graph full: this frame becomes the pending one.
  if (pending_ >= 0) {
    free_.push_back(pending_);
    ++stats_.dropped;
  }
  pending_ = slot;
  lock.unlock();
  changed_.notify_all();
  return std::nullopt;
}

std::optional<Admission> FrameGate::complete(int slot) {
  std::optional<Admission> next;
  {
    std::lock_guard lock(mutex_);
    ++stats_.completed;
    free_.push_back(slot);
    if (pending_ >= 0) {
      next = admit_locked(pending_);
      pending_ = -1;
    } else {
      --in_flight_;
    }
  }
  changed_.notify_all();
  return next;
}

void FrameGate::close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

void FrameGate::wait_idle() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return in_flight_ == 0 && pending_ < 0; });
}

GateStats FrameGate::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace hmc::pipeline
