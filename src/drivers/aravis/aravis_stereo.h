// A live stereo head on Aravis cameras, as a StereoSource (DESIGN.md, "drivers").
//
// Two cameras paired by timestamp (mapped device times within sync.tolerance_ms) or by trigger
// id (the id offset between the cameras is learnt from a first pair matched by time, and
// learnt again when matching ids turn out half a period apart), or one side-by-side camera
// whose image is split into left | right. With host-clock pairing, the first frames of a
// freshly opened camera only teach its clock mapping and are dropped. Unpaired frames are
// dropped and counted; damaged (incomplete) frames are dropped by the camera and counted,
// never passed on.
//
// Each camera has a capture thread that blocks on its Aravis stream. A camera that reports
// control lost, or sends no frame for sync.lost_timeout_ms, is logged as lost, closed, and
// reopened every sync.reopen_interval_ms, while the other camera keeps streaming (its frames
// are dropped as unpaired until the pair is whole again). In software_trigger mode a trigger
// thread triggers both cameras at sync.frame_rate_hz.
//
// Frames carry device timestamps mapped to host monotonic time (t_left_ns, t_right_ns), the
// host time next() released them (t_capture_ns), pan = tilt = 0, and images in the processing
// format (BGR8, or grey from Mono8 cameras).
//
// Thread-safety: one consumer thread calls next(); stop(), stats(), health() and
// wait_for_connection() may be called from any thread.
#pragma once

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "drivers/aravis/aravis_camera.h"
#include "drivers/aravis/aravis_config.h"
#include "drivers/stereo_source.h"
#include "model/calibration.h"

namespace hmc::drivers {

/// The state of one camera of the rig, for status displays and tests.
struct CameraHealth {
  std::string label;       ///< e.g. "right camera (serial 'RIGHT01', address 127.0.0.2)"
  bool connected = false;  ///< open and streaming
  uint64_t frames = 0;     ///< complete frames received from this camera, over all opens
  uint64_t lost = 0;       ///< times the camera was declared lost
  uint64_t reopens = 0;    ///< times it was opened again after being lost
  uint64_t dropped = 0;    ///< its frames dropped unpaired (partner missing, no match)
  CameraStats stats;       ///< Aravis counters summed over all opens
};

class AravisStereo : public StereoSource {
 public:
  /// Opens and starts the cameras of `rig`. ROI sizes default to the calibrated image sizes
  /// (twice the width for side_by_side). Throws CameraError naming the camera when one cannot
  /// be opened or configured, or when both entries turn out to be the same device.
  AravisStereo(const model::StereoCalibration& calibration, const AravisRigConfig& rig);
  /// Reads calibration and live keys from one rig.yaml.
  static std::unique_ptr<AravisStereo> open_rig_file(const std::filesystem::path& rig_yaml);
  ~AravisStereo() override;
  AravisStereo(const AravisStereo&) = delete;
  AravisStereo& operator=(const AravisStereo&) = delete;

  /// Blocks until the next pair (or stop()). Rethrows an unrecoverable camera error (e.g. a
  /// camera that switched to a pixel format hmc cannot convert).
  bool next(StereoFrame& out) override;
  void stop() override;
  SourceStats stats() const override;
  const model::StereoCalibration& calibration() const override { return calibration_; }

  /// 2, or 1 for a side-by-side camera.
  int camera_count() const { return camera_count_; }
  /// Camera 0 is left (or the side-by-side camera), 1 is right.
  CameraHealth health(int camera) const;
  /// Waits until camera `camera` is (or is no longer) connected; false on timeout.
  bool wait_for_connection(int camera, bool connected, std::chrono::milliseconds timeout) const;
  /// Pairs dropped because no partner matched, both sides counted once per dropped frame.
  uint64_t unmatched() const;

 private:
  struct Channel;

  void capture_loop(Channel& ch);
  void trigger_loop();
  bool reopen(Channel& ch);
  void declare_lost(Channel& ch, const std::string& why);
  bool try_pair(int& left_slot, int& right_slot);
  void drop_front(Channel& ch);

  model::StereoCalibration calibration_;
  AravisRigConfig rig_;
  PairBy pair_by_ = PairBy::kTimestamp;
  int camera_count_ = 2;
  std::array<std::unique_ptr<Channel>, 2> channels_;
  std::mutex discovery_mutex_;

  mutable std::mutex mutex_;                   ///< guards everything below and channel queues
  mutable std::condition_variable frames_cv_;  ///< a frame was queued, a camera changed state
  std::condition_variable stop_cv_;            ///< wakes timed waits on stop()
  bool stopping_ = false;
  std::exception_ptr error_;
  bool offset_known_ = false;
  int64_t id_offset_ = 0;  ///< right id - left id, trigger-id pairing
  uint64_t seq_ = 0;
  uint64_t frames_out_ = 0;
  uint64_t unmatched_ = 0;

  std::thread trigger_thread_;
};

}  // namespace hmc::drivers
