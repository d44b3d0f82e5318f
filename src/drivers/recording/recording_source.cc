#include "drivers/recording/recording_source.h"

#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <stdexcept>
#include <utility>

namespace hmc::drivers {

RecordingSource::RecordingSource(std::unique_ptr<StereoSource> inner,
                                 const std::filesystem::path& dir,
                                 const RecordingSourceConfig& config)
    : inner_(inner ? std::move(inner)
                   : throw std::invalid_argument("RecordingSource: no source to wrap")),
      dir_(dir),
      config_(config),
      recorder_(dir, inner_->calibration(), config.recorder),
      slots_(static_cast<std::size_t>(std::max(1, config.queue_frames))) {
  writer_ = std::thread([this] { run(); });
  spdlog::info("recording to {} ({} frames buffered, {} when full)", dir_.string(), slots_.size(),
               config_.block_when_full ? "wait" : "skip");
}

RecordingSource::~RecordingSource() { close(); }

bool RecordingSource::next(StereoFrame& out) {
  if (!inner_->next(out)) return false;
  std::unique_lock lock(mutex_);
  if (closing_ || failed_) {
    ++stats_.frames_skipped;
    return true;
  }
  if (count_ == slots_.size()) {
    if (!config_.block_when_full) {
      if (stats_.frames_skipped++ == 0) {
        spdlog::warn("recording {}: the writer is behind, frames are skipped (counted)",
                     dir_.string());
      }
      return true;
    }
    slot_free_.wait(lock, [&] { return count_ < slots_.size() || failed_; });
    if (failed_) {
      ++stats_.frames_skipped;
      return true;
    }
  }
  StereoFrame& slot = slots_[(head_ + count_) % slots_.size()];
  lock.unlock();
  // The slot is outside [head_, head_ + count_), so the writer does not touch it.
  slot.seq = out.seq;
  slot.t_left_ns = out.t_left_ns;
  slot.t_right_ns = out.t_right_ns;
  slot.t_capture_ns = out.t_capture_ns;
  slot.pan_rad = out.pan_rad;
  slot.tilt_rad = out.tilt_rad;
  out.left.copyTo(slot.left);
  out.right.copyTo(slot.right);
  lock.lock();
  if (failed_) {  // the writer gave up while the frame was copied
    ++stats_.frames_skipped;
    return true;
  }
  ++count_;
  wake_writer_.notify_one();
  return true;
}

void RecordingSource::run() {
  std::unique_lock lock(mutex_);
  while (true) {
    wake_writer_.wait(lock, [&] { return count_ > 0 || closing_; });
    if (count_ == 0) return;  // closing and drained
    StereoFrame& frame = slots_[head_];
    lock.unlock();
    std::string error;
    std::string bad_frame;
    try {
      recorder_.write(frame);
    } catch (const std::invalid_argument& e) {
      bad_frame = e.what();  // this frame breaks the format (size, type): skip it alone
    } catch (const std::exception& e) {
      error = e.what();
    }
    lock.lock();
    head_ = (head_ + 1) % slots_.size();
    --count_;
    if (!bad_frame.empty()) {
      ++stats_.frames_skipped;
      spdlog::warn("recording {}: frame {} not recorded: {}", dir_.string(), frame.seq, bad_frame);
    } else if (error.empty()) {
      ++stats_.frames_recorded;
    } else {
      spdlog::error("recording {} stopped: {}", dir_.string(), error);
      stats_.error = error;
      failed_ = true;
      stats_.frames_skipped += 1 + count_;
      count_ = 0;
    }
    slot_free_.notify_all();
  }
}

void RecordingSource::close() {
  {
    std::lock_guard lock(mutex_);
    if (closing_ && !writer_.joinable()) return;
    closing_ = true;
  }
  wake_writer_.notify_one();
  if (writer_.joinable()) writer_.join();
  try {
    recorder_.close();
  } catch (const std::exception& e) {
    std::lock_guard lock(mutex_);
    spdlog::error("recording {}: {}", dir_.string(), e.what());
    if (stats_.error.empty()) stats_.error = e.what();
  }
}

RecordingStats RecordingSource::recording_stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

SourceStats RecordingSource::stats() const {
  SourceStats s = inner_->stats();
  const RecordingStats r = recording_stats();
  s.detail += fmt::format("{}recording {}: {} frames written, {} skipped{}{}",
                          s.detail.empty() ? "" : "; ", dir_.string(), r.frames_recorded,
                          r.frames_skipped, r.error.empty() ? "" : ", stopped: ", r.error);
  return s;
}

}  // namespace hmc::drivers
