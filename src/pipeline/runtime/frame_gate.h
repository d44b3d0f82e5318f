// Admission control between the frame source and the processing graph, over a fixed ring of
// frame slots (indices 0..slots-1; the slots themselves live with the caller).
//
// The source thread takes a free slot (acquire), fills it, and offers it. A slot is admitted
// into the graph while fewer than max_in_flight frames are inside; otherwise:
//   - kBlock (replay --every-frame): offer() blocks until a frame leaves, so nothing drops;
//   - kLatestWins (live, --realtime): the slot waits as the single pending frame; a newer
//     offer replaces it and the stale one counts as dropped. When a frame leaves, complete()
//     admits the pending one at once, so the graph always works on the newest frame.
// Admitted frames get consecutive ordinals 0, 1, 2... (the graph's sequencers key on them).
// Blocking uses a condition variable; close() wakes every waiter.
// Thread-safety: all methods are thread-safe. acquire/offer from one source thread;
// complete from the graph's last stage.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <vector>

namespace hmc::pipeline {

enum class GatePolicy { kBlock, kLatestWins };

struct Admission {
  int slot = -1;
  uint64_t ordinal = 0;  ///< 0, 1, 2... in admission order
};

struct GateStats {
  uint64_t offered = 0;    ///< frames the source offered
  uint64_t admitted = 0;   ///< frames let into the graph
  uint64_t dropped = 0;    ///< stale frames replaced by newer ones (latest-wins only)
  uint64_t completed = 0;  ///< frames that left the graph
};

class FrameGate {
 public:
  /// Slots needed for a policy and depth: in flight, plus the one being filled, plus the
  /// pending one for latest-wins.
  static int slots_needed(GatePolicy policy, int max_in_flight) {
    return max_in_flight + (policy == GatePolicy::kLatestWins ? 2 : 1);
  }
  /// Throws std::invalid_argument for max_in_flight < 1 or too few slots.
  FrameGate(GatePolicy policy, int slots, int max_in_flight);

  /// A free slot to fill; blocks while none is free. Nothing after close().
  std::optional<int> acquire();
  /// Gives back a slot acquired but not offered (end of stream, read error).
  void release_unused(int slot);
  /// Offers a filled slot. Returns the admission to submit now, if any. kBlock may block.
  /// After close() the slot is freed and nothing is admitted.
  std::optional<Admission> offer(int slot);
  /// A frame left the graph; its slot becomes free. Returns the pending frame's admission
  /// (latest-wins) to submit now, if any.
  std::optional<Admission> complete(int slot);
  /// No more offers: wakes blocked acquire/offer calls. Frames in flight finish normally.
  void close();
  /// Blocks until no frame is in flight or pending.
  void wait_idle();

  GateStats stats() const;
  GatePolicy policy() const { return policy_; }

 private:
  Admission admit_locked(int slot);

  const GatePolicy policy_;
  const int max_in_flight_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<int> free_;  ///< sized once at construction
  int in_flight_ = 0;
  int pending_ = -1;
  bool closed_ = false;
  uint64_t next_ordinal_ = 0;
  GateStats stats_;
};

}  // namespace hmc::pipeline
