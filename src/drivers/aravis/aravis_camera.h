// One GigE Vision / USB3 Vision camera through Aravis: opened by serial, user id or address,
// configured (pixel format, ROI, binning, exposure, gain, frame rate, trigger, GigE transport),
// streaming into a pool of buffers preallocated at open.
//
// Every GError stops here: failures become CameraError whose message names the camera (its
// role and identity), the operation, and what to do. Device timestamps are mapped to host
// monotonic time with DeviceClockMapper.
//
// Thread-safety: grab() is called from one thread (the camera's capture thread).
// software_trigger(), control_lost() and stats() may be called from any thread concurrently
// with grab(). Construction and destruction are not concurrent with anything else.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/aravis/aravis_config.h"
#include "drivers/aravis/clock_mapper.h"
#include "drivers/aravis/pixel_convert.h"

// Aravis types, kept out of the header so users need not see GLib.
struct _ArvCamera;
struct _ArvStream;
struct _ArvBuffer;

namespace hmc::drivers {

/// A camera could not be found, opened, configured or driven. The message names the camera.
class CameraError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Counters of one open camera, all monotonic while it is open.
struct CameraStats {
  uint64_t completed = 0;        ///< buffers Aravis completed (whole frames received)
  uint64_t failed = 0;           ///< buffers Aravis gave up on (missing packets, timeouts)
  uint64_t underruns = 0;        ///< frames lost because no buffer was free
  uint64_t resent_packets = 0;   ///< GigE packets the camera resent on request
  uint64_t missing_packets = 0;  ///< GigE packets never received
  uint64_t missing_frames = 0;   ///< GigE frames of which no packet came (gaps in frame ids)
  uint64_t incomplete = 0;       ///< buffers popped with a non-success status and dropped

  CameraStats& operator+=(const CameraStats& o);
};

/// What AravisCamera needs beyond the per-camera config.
struct CameraRequest {
  std::string role = "camera";  ///< "left", "right" or "side-by-side", for messages
  CameraSourceConfig source;
  TriggerMode trigger = TriggerMode::kFreeRun;
  double frame_rate_hz = 30.0;  ///< free-run frame rate, Hz
  int default_width = 0;        ///< ROI width when source.width is 0 (calibrated size), px
  int default_height = 0;       ///< ROI height when source.height is 0, px
  /// Serialises use of Aravis' process-wide device list (discovery, open) between cameras
  /// opened from different threads; may be null when only one thread opens cameras.
  std::mutex* discovery_mutex = nullptr;
  /// The cameras the rig opened already, so that one device named twice (say by serial and
  /// by address) is reported as such.
  struct OpenCamera {
    std::string serial;
    std::string address;
    std::string label;
  };
  std::vector<OpenCamera> already_open;
};

/// One frame of one camera, in the processing format.
struct CameraFrame {
  cv::Mat image;             ///< BGR8, or 8-bit grey for a Mono8 camera
  uint64_t frame_id = 0;     ///< device frame (trigger) id, unwrapped to 64 bits
  int64_t t_device_ns = 0;   ///< device timestamp, ns (device clock)
  int64_t t_host_ns = 0;     ///< device timestamp mapped to host monotonic time, ns
  int64_t t_arrival_ns = 0;  ///< host monotonic time the first packet arrived, ns
};

class AravisCamera {
 public:
  /// Finds, opens, configures the camera and starts acquisition. Throws CameraError naming
  /// the camera: not found, identity mismatch, unsupported pixel format, a setting refused.
  explicit AravisCamera(const CameraRequest& request);
  ~AravisCamera();
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;

  enum class Grab { kFrame, kIncomplete, kTimeout };

  /// Waits up to `timeout_us` for the next buffer. kFrame: `out` holds a complete frame
  /// (its image reused when the size matches). kIncomplete: a damaged frame was dropped and
  /// counted. kTimeout: nothing arrived. Throws CameraError only for a frame it cannot
  /// convert (a payload smaller than the image).
  Grab grab(CameraFrame& out, uint64_t timeout_us);

  /// Issues one software trigger. Returns false (and logs) if the camera did not accept it.
  bool software_trigger();

  /// True once the device reported that the control channel was lost (heartbeat failed).
  bool control_lost() const { return control_lost_.load(); }
  /// Tells the camera it is gone, so the destructor does not wait on commands to it.
  void mark_lost() { control_lost_.store(true); }

  CameraStats stats() const;
  /// Frames the device-to-host clock model has learnt from (grab() thread only).
  int clock_samples() const { return clock_.samples(); }

  /// "left camera (serial 'LEFT01', address 127.0.0.1)" for messages.
  const std::string& label() const { return label_; }
  const std::string& serial() const { return serial_; }
  const std::string& address() const { return address_; }
  int width() const { return width_; }
  int height() const { return height_; }
  CameraPixelFormat pixel_format() const { return format_; }
  /// Negotiated GigE packet size, bytes (0 for USB3 Vision).
  int packet_size() const { return packet_size_; }

 private:
  void open();
  void configure();
  void start_stream();
  [[noreturn]] void fail(const std::string& what, const std::string& detail) const;
  [[noreturn]] void fail_named_twice(const std::string& other_label) const;

  CameraRequest request_;
  std::string label_;
  std::string serial_;
  std::string address_;
  _ArvCamera* camera_ = nullptr;
  _ArvStream* stream_ = nullptr;
  unsigned long control_lost_handler_ = 0;
  std::atomic<bool> control_lost_{false};

  int width_ = 0;
  int height_ = 0;
  CameraPixelFormat format_ = CameraPixelFormat::kMono8;
  int packet_size_ = 0;
  std::size_t payload_ = 0;
  /// Buffer memory, allocated once at open and lent to Aravis for the camera's lifetime.
  std::vector<std::vector<uint8_t>> storage_;

  DeviceClockMapper clock_;
  uint64_t last_raw_id_ = 0;
  uint64_t unwrapped_id_ = 0;
  bool have_id_ = false;
  std::atomic<uint64_t> incomplete_{0};

  std::mutex control_mutex_;  ///< serialises control-channel commands across threads
};

}  // namespace hmc::drivers
