#include "drivers/aravis/aravis_stereo.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

#include "core/clock.h"

namespace hmc::drivers {

namespace {

// FIFO of slot indices with a capacity fixed at construction (no allocation afterwards).
class SlotQueue {
 public:
  explicit SlotQueue(int capacity) : items_(static_cast<std::size_t>(capacity)) {}
  bool empty() const { return count_ == 0; }
  int size() const { return count_; }
  int front() const { return items_[head_]; }
  void push(int slot) {
    items_[(head_ + count_) % items_.size()] = slot;
    ++count_;
  }
  int pop() {
    const int slot = items_[head_];
    head_ = (head_ + 1) % items_.size();
    --count_;
    return slot;
  }

 private:
  std::vector<int> items_;
  std::size_t head_ = 0;
  int count_ = 0;
};

constexpr uint64_t kGrabTimeoutUs = 100'000;  // bounds how late a lost camera is noticed
// Frames a freshly opened camera streams before host-clock pairing trusts its clock mapping:
// the first arrivals include start-up delays that the mapping has not yet seen past.
constexpr int kClockSettleFrames = 10;

}  // namespace

struct AravisStereo::Channel {
  Channel(int index, CameraRequest request, int slot_count)
      : index(index),
        request(std::move(request)),
        slots(static_cast<std::size_t>(slot_count)),
        free(slot_count),
        queued(slot_count) {
    for (int i = 0; i < slot_count; ++i) free.push(i);
  }

  int index;
  CameraRequest request;
  std::string label;

  // The capture thread owns `camera` and replaces it; other threads use it under camera_mutex.
  std::unique_ptr<AravisCamera> camera;
  mutable std::mutex camera_mutex;
  std::thread thread;

  // Guarded by AravisStereo::mutex_. A slot is in `free`, in `queued`, being filled by the
  // capture thread, or being copied out by next().
  std::vector<CameraFrame> slots;
  SlotQueue free;
  SlotQueue queued;
  bool connected = false;
  int64_t last_frame_ns = 0;
  int incomplete_since_frame = 0;  ///< why a camera went quiet: broken frames or silence
  uint64_t frames = 0;
  uint64_t lost = 0;
  uint64_t reopens = 0;
  uint64_t dropped = 0;
  CameraStats past;  ///< counters of cameras closed since the start
};

AravisStereo::AravisStereo(const model::StereoCalibration& calibration, const AravisRigConfig& rig)
    : calibration_(calibration), rig_(rig), pair_by_(rig.sync.effective_pair_by()) {
  // Rigs built in code get the checks a rig.yaml gets, with the camera named.
  rig_.sync.validate();
  const auto check = [](const CameraSourceConfig& source, const char* role) {
    try {
      source.validate();
    } catch (const config::ConfigError& e) {
      throw CameraError(std::string(role) + " camera (" + source.identity() + "): " + e.what());
    }
  };
  check(rig_.left, rig_.sync.mode == SyncMode::kSideBySide ? "side-by-side" : "left");
  if (rig_.right) check(*rig_.right, "right");
  const bool side_by_side = rig.sync.mode == SyncMode::kSideBySide;
  camera_count_ = side_by_side ? 1 : 2;
  if (!side_by_side && !rig.right) {
    throw CameraError("live rig: the right camera has no source; name it or use side_by_side");
  }
  TriggerMode trigger = TriggerMode::kFreeRun;
  if (rig.sync.mode == SyncMode::kSoftwareTrigger) trigger = TriggerMode::kSoftware;
  if (rig.sync.mode == SyncMode::kHardwareTrigger) trigger = TriggerMode::kHardware;
  const int slot_count = rig.sync.queue_depth + 2;

  for (int i = 0; i < camera_count_; ++i) {
    CameraRequest request;
    request.role = side_by_side ? "side-by-side" : (i == 0 ? "left" : "right");
    request.source = i == 0 ? rig.left : *rig.right;
    request.trigger = trigger;
    request.frame_rate_hz = rig.sync.frame_rate_hz;
    const model::CameraCalibration& cal = i == 0 ? calibration.left : calibration.right;
    request.default_width = side_by_side ? 2 * cal.width : cal.width;
    request.default_height = cal.height;
    request.discovery_mutex = &discovery_mutex_;
    channels_[i] = std::make_unique<Channel>(i, request, slot_count);
  }

  // Opened one after the other so that a bad entry fails start-up with its own message.
  for (int i = 0; i < camera_count_; ++i) {
    Channel& ch = *channels_[i];
    for (int j = 0; j < i; ++j) {
      const AravisCamera& other = *channels_[j]->camera;
      ch.request.already_open.push_back({other.serial(), other.address(), other.label()});
    }
    ch.camera = std::make_unique<AravisCamera>(ch.request);
    ch.label = ch.camera->label();
    ch.connected = true;
    ch.last_frame_ns = monotonic_now_ns();
  }
  if (camera_count_ == 2) {
    const AravisCamera& l = *channels_[0]->camera;
    const AravisCamera& r = *channels_[1]->camera;
    if (l.serial() == r.serial() && l.address() == r.address()) {
      throw CameraError("live rig: left and right name the same device, " + l.label() +
                        "; give each camera its own serial or address");
    }
    if (!side_by_side &&
        (l.width() != calibration.left.width || l.height() != calibration.left.height ||
         r.width() != calibration.right.width || r.height() != calibration.right.height)) {
      spdlog::warn("live rig: camera images ({}x{}, {}x{}) differ from the calibrated sizes",
                   l.width(), l.height(), r.width(), r.height());
    }
  }
  spdlog::info("live rig sync: {}", config::dump(rig_.sync));
  for (int i = 0; i < camera_count_; ++i) {
    Channel& ch = *channels_[i];
    spdlog::info("{} source: {}", ch.label, config::dump(ch.request.source));
    ch.thread = std::thread([this, &ch] { capture_loop(ch); });
  }
  if (trigger == TriggerMode::kSoftware) trigger_thread_ = std::thread([this] { trigger_loop(); });
}

std::unique_ptr<AravisStereo> AravisStereo::open_rig_file(const std::filesystem::path& rig_yaml) {
  return std::make_unique<AravisStereo>(model::load_stereo_calibration(rig_yaml),
                                        load_aravis_rig(rig_yaml));
}

AravisStereo::~AravisStereo() {
  stop();
  if (trigger_thread_.joinable()) trigger_thread_.join();
  for (auto& ch : channels_) {
    if (ch && ch->thread.joinable()) ch->thread.join();
  }
}

void AravisStereo::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  frames_cv_.notify_all();
  stop_cv_.notify_all();
}

void AravisStereo::trigger_loop() {
  const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rig_.sync.frame_rate_hz));
  auto next = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopping_) {
    if (stop_cv_.wait_until(lock, next, [this] { return stopping_; })) break;
    lock.unlock();
    for (int i = 0; i < camera_count_; ++i) {
      Channel& ch = *channels_[i];
      std::lock_guard<std::mutex> camera_lock(ch.camera_mutex);
      if (ch.camera) ch.camera->software_trigger();
    }
    next += period;
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now + period;  // fell behind: skip rather than burst
    lock.lock();
  }
}

bool AravisStereo::reopen(Channel& ch) {
  std::unique_ptr<AravisCamera> camera;
  try {
    camera = std::make_unique<AravisCamera>(ch.request);
  } catch (const CameraError& e) {
    spdlog::debug("{}: still unavailable: {}", ch.label, e.what());
    return false;
  }
  {
    std::lock_guard<std::mutex> camera_lock(ch.camera_mutex);
    ch.camera = std::move(camera);
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ch.connected = true;
    ch.reopens += 1;
    ch.last_frame_ns = monotonic_now_ns();
    ch.incomplete_since_frame = 0;
    offset_known_ = false;  // the reopened camera counts its frames from a new origin
  }
  spdlog::info("{}: reconnected", ch.label);
  frames_cv_.notify_all();
  return true;
}

void AravisStereo::declare_lost(Channel& ch, const std::string& why) {
  spdlog::warn("{}: lost ({}); the other camera keeps streaming, reopening every {} ms", ch.label,
               why, rig_.sync.reopen_interval_ms);
  std::unique_ptr<AravisCamera> gone;
  ch.camera->mark_lost();  // first, so the trigger thread stops commanding it
  {
    std::lock_guard<std::mutex> camera_lock(ch.camera_mutex);
    const CameraStats last = ch.camera->stats();
    gone = std::move(ch.camera);
    std::lock_guard<std::mutex> lock(mutex_);
    ch.past += last;
    ch.connected = false;
    ch.lost += 1;
    while (!ch.queued.empty()) drop_front(ch);
  }
  frames_cv_.notify_all();
  gone.reset();  // may wait on the dead device; no lock is held
}

void AravisStereo::capture_loop(Channel& ch) {
  const int64_t lost_after_ns = int64_t{rig_.sync.lost_timeout_ms} * 1'000'000;
  const auto reopen_interval = std::chrono::milliseconds(rig_.sync.reopen_interval_ms);
  try {
    while (true) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (stopping_) return;
      }
      if (!ch.camera) {
        if (reopen(ch)) continue;
        std::unique_lock<std::mutex> lock(mutex_);
        stop_cv_.wait_for(lock, reopen_interval, [this] { return stopping_; });
        continue;
      }
      int slot = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (ch.free.empty()) drop_front(ch);  // the consumer is behind: the oldest frame goes
        slot = ch.free.pop();
      }
      const AravisCamera::Grab got = ch.camera->grab(ch.slots[slot], kGrabTimeoutUs);
      const int64_t now = monotonic_now_ns();
      const bool settling = camera_count_ == 2 && rig_.sync.pair_clock == PairClock::kHost &&
                            ch.camera->clock_samples() < kClockSettleFrames;
      std::string lost_why;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (got == AravisCamera::Grab::kFrame) {
          if (settling) {
            ch.free.push(slot);
            ch.dropped += 1;
            unmatched_ += 1;
          } else {
            ch.queued.push(slot);
          }
          ch.frames += 1;
          ch.last_frame_ns = now;
          ch.incomplete_since_frame = 0;
        } else {
          ch.free.push(slot);
          if (got == AravisCamera::Grab::kIncomplete) ch.incomplete_since_frame += 1;
          if (ch.camera->control_lost()) {
            lost_why = "control channel lost";
          } else if (now - ch.last_frame_ns > lost_after_ns) {
            lost_why = fmt::format("no complete frame for {} ms, {} incomplete ones",
                                   (now - ch.last_frame_ns) / 1'000'000, ch.incomplete_since_frame);
          }
        }
      }
      if (got == AravisCamera::Grab::kFrame) frames_cv_.notify_all();
      if (!lost_why.empty()) declare_lost(ch, lost_why);
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_) error_ = std::current_exception();
    stopping_ = true;
    frames_cv_.notify_all();
    stop_cv_.notify_all();
  }
}

void AravisStereo::drop_front(Channel& ch) {
  ch.free.push(ch.queued.pop());
  ch.dropped += 1;
  unmatched_ += 1;
}

bool AravisStereo::try_pair(int& left_slot, int& right_slot) {
  Channel& l = *channels_[0];
  Channel& r = *channels_[1];
  // A camera without its partner cannot make pairs; its frames would only grow stale.
  if (!r.connected) {
    while (!l.queued.empty()) drop_front(l);
  }
  if (!l.connected) {
    while (!r.queued.empty()) drop_front(r);
  }
  const int64_t tolerance_ns = static_cast<int64_t>(rig_.sync.tolerance_ms * 1e6);
  const int64_t id_check_ns =
      std::max(tolerance_ns, static_cast<int64_t>(0.5e9 / rig_.sync.frame_rate_hz));
  while (!l.queued.empty() && !r.queued.empty()) {
    const CameraFrame& a = l.slots[l.queued.front()];
    const CameraFrame& b = r.slots[r.queued.front()];
    bool match = false;
    bool drop_left = false;
    const int64_t dt = rig_.sync.pair_clock == PairClock::kDevice ? a.t_device_ns - b.t_device_ns
                                                                  : a.t_host_ns - b.t_host_ns;
    if (pair_by_ == PairBy::kTriggerId && offset_known_) {
      const int64_t expected = static_cast<int64_t>(a.frame_id) + id_offset_;
      const int64_t id = static_cast<int64_t>(b.frame_id);
      if (id == expected && std::llabs(dt) > id_check_ns) {
        // Matching ids half a period apart: the offset was learnt from a wrong pair (a
        // camera that fired late on its first trigger); learn it again by time.
        spdlog::debug("trigger ids {} and {} are {:.1f} ms apart; relearning the offset",
                      a.frame_id, b.frame_id, dt / 1e6);
        offset_known_ = false;
        continue;
      }
      match = id == expected;
      drop_left = id > expected;
    } else {
      match = std::llabs(dt) <= tolerance_ns;
      drop_left = dt < 0;
      if (match && pair_by_ == PairBy::kTriggerId) {
        id_offset_ = static_cast<int64_t>(b.frame_id) - static_cast<int64_t>(a.frame_id);
        offset_known_ = true;
        spdlog::debug("trigger ids: right = left + {} (from left {}, right {})", id_offset_,
                      a.frame_id, b.frame_id);
      }
    }
    if (match) {
      left_slot = l.queued.pop();
      right_slot = r.queued.pop();
      return true;
    }
    spdlog::debug("unpaired: left id {} t {} | right id {} t {} | dt {:.2f} ms", a.frame_id,
                  a.t_host_ns, b.frame_id, b.t_host_ns, (a.t_host_ns - b.t_host_ns) / 1e6);
    drop_front(drop_left ? l : r);
  }
  return false;
}

bool AravisStereo::next(StereoFrame& out) {
  std::unique_lock<std::mutex> lock(mutex_);
  int left_slot = -1;
  int right_slot = -1;
  while (true) {
    if (error_) std::rethrow_exception(error_);
    if (stopping_) return false;
    if (camera_count_ == 1) {
      if (!channels_[0]->queued.empty()) {
        left_slot = channels_[0]->queued.pop();
        break;
      }
    } else if (try_pair(left_slot, right_slot)) {
      break;
    }
    frames_cv_.wait(lock);
  }
  lock.unlock();

  // The slots now belong to this thread until they are freed below.
  Channel& l = *channels_[0];
  const CameraFrame& a = l.slots[left_slot];
  if (camera_count_ == 1) {
    const int half = a.image.cols / 2;
    a.image.colRange(0, half).copyTo(out.left);
    a.image.colRange(half, 2 * half).copyTo(out.right);
    out.t_left_ns = a.t_host_ns;
    out.t_right_ns = a.t_host_ns;
  } else {
    const CameraFrame& b = channels_[1]->slots[right_slot];
    a.image.copyTo(out.left);
    b.image.copyTo(out.right);
    out.t_left_ns = a.t_host_ns;
    out.t_right_ns = b.t_host_ns;
  }
  out.pan_rad = 0.0;
  out.tilt_rad = 0.0;
  out.stages.clear();
  out.t_capture_ns = monotonic_now_ns();

  lock.lock();
  l.free.push(left_slot);
  if (right_slot >= 0) channels_[1]->free.push(right_slot);
  out.seq = seq_++;
  frames_out_ += 1;
  return true;
}

CameraHealth AravisStereo::health(int camera) const {
  const Channel& ch = *channels_.at(static_cast<std::size_t>(camera));
  CameraHealth h;
  CameraStats live;
  {
    std::lock_guard<std::mutex> camera_lock(ch.camera_mutex);
    if (ch.camera) live = ch.camera->stats();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  h.label = ch.label;
  h.connected = ch.connected;
  h.frames = ch.frames;
  h.lost = ch.lost;
  h.reopens = ch.reopens;
  h.dropped = ch.dropped;
  h.stats = ch.past;
  h.stats += live;
  return h;
}

bool AravisStereo::wait_for_connection(int camera, bool connected,
                                       std::chrono::milliseconds timeout) const {
  const Channel& ch = *channels_.at(static_cast<std::size_t>(camera));
  std::unique_lock<std::mutex> lock(mutex_);
  return frames_cv_.wait_for(lock, timeout, [&] { return ch.connected == connected; });
}

uint64_t AravisStereo::unmatched() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return unmatched_;
}

SourceStats AravisStereo::stats() const {
  SourceStats s;
  std::string detail;
  uint64_t incomplete = 0;
  for (int i = 0; i < camera_count_; ++i) {
    const CameraHealth h = health(i);
    incomplete += h.stats.incomplete;
    s.reconnects += h.reopens;
    detail += fmt::format(
        "{}{}: {}, frames {}, completed {}, failed {}, underruns {}, resent packets {}, missing "
        "packets {}, missing frames {}, incomplete {}, unpaired {}, lost {}, reopened {}",
        detail.empty() ? "" : "\n", h.label, h.connected ? "connected" : "LOST", h.frames,
        h.stats.completed, h.stats.failed, h.stats.underruns, h.stats.resent_packets,
        h.stats.missing_packets, h.stats.missing_frames, h.stats.incomplete, h.dropped, h.lost,
        h.reopens);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  s.frames_out = frames_out_;
  s.frames_dropped = unmatched_ + incomplete;
  s.detail = std::move(detail);
  return s;
}

}  // namespace hmc::drivers
