// --http: a read-only live view of the tracker, served by cpp-httplib on its own threads.
//
//   GET /             a small HTML page: the overlay (the MJPEG stream) and the status,
//                     refreshed from /status.json by the page's script
//   GET /stream.mjpg  the overlay as an MJPEG stream (multipart/x-mixed-replace), one JPEG
//                     part per frame the view takes
//   GET /frame.jpg    the next overlay frame as one JPEG (for pages that refresh an image)
//   GET /status.json  the latest status (keys below)
//   anything else     405 (any other method) or 404 (any other path)
//
// The tracker hands frames and status over through one latest-wins slot: push() copies into
// the slot only when it can take the slot's lock at once, and overwrites what is there, so a
// frame no viewer has taken yet is dropped (counted), never queued, and push() never waits,
// whatever the clients do. JPEG encoding and all socket I/O run on the server's threads.
// wants_frames() is true only while a client waits for a frame, so the tracker draws no
// overlay for the view when nobody watches.
//
// status.json: {"seq", "status" (searching|tracking|lost), "fps" (output rate, 1/s),
// "latency_ms" {"p50", "p95", "p99"} (capture->estimate since the start), "frames_in",
// "frames_processed", "frames_dropped" (stale frames the gate dropped), "frames_failed",
// "ess", "spread_m" {<joint>: weighted RMS distance of the particles to the joint, m},
// "view" {"frames_pushed", "frames_dropped", "frames_sent", "viewers"}}. Non-finite numbers
// are null.
// Units: as in status.json; images are BGR 8-bit of any size (the processed left image).
// Thread-safety: push(), wants_frames() and stats() may be called from any one thread (the
// tracker's serial view stage) while the server runs; construction and destruction from one
// thread. The server ignores SIGPIPE process-wide (a closed client must not kill the process).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <string_view>
#include <thread>

#include "model/body_model.h"
#include "pf/core/track_status.h"

namespace hmc::pipeline {

/// Where the view listens. A bare port ("8080" or ":8080") means 127.0.0.1; any other host
/// must be written out ("0.0.0.0:8080", "192.168.1.5:8080", "[::1]:8080").
struct LiveViewAddress {
  std::string host;  ///< numeric IPv4 or IPv6 address
  int port = 0;      ///< 0: any free port (see LiveView::port())
  bool loopback = true;

  /// Parses HOST:PORT, :PORT, PORT or localhost:PORT. Throws std::invalid_argument naming
  /// `text` when it is not one of these (a host name other than localhost, a bad port).
  static LiveViewAddress parse(std::string_view text);
  std::string to_string() const;
};

/// What the page shows beside the image; plain values, copied into the slot on push().
struct LiveStatus {
  uint64_t seq = 0;
  pf::TrackStatus status = pf::TrackStatus::kSearching;
  double fps = 0.0;  ///< output rate, 1/s
  double latency_p50_ms = 0.0;
  double latency_p95_ms = 0.0;
  double latency_p99_ms = 0.0;
  uint64_t frames_in = 0;
  uint64_t frames_processed = 0;
  uint64_t frames_dropped = 0;  ///< by the tracker's gate (realtime)
  uint64_t frames_failed = 0;
  double ess = 0.0;
  std::array<double, model::kJointCount> spread_m{};
};

struct LiveViewStats {
  uint64_t frames_pushed = 0;   ///< push() calls with a frame
  uint64_t frames_dropped = 0;  ///< pushed frames no client took (overwritten, or slot busy)
  uint64_t frames_sent = 0;     ///< JPEG frames written to clients
  int viewers = 0;              ///< clients waiting for frames now
};

class LiveView {
 public:
  /// Binds `address` and starts serving. Throws std::runtime_error naming the address when
  /// it cannot be bound (e.g. "address already in use").
  explicit LiveView(const LiveViewAddress& address);
  /// Stops the server; open streams end.
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  /// The bound port (the chosen one when the address asked for port 0).
  int port() const { return port_; }
  /// "http://HOST:PORT/".
  std::string url() const;

  /// True while at least one client waits for a frame: only then is a frame worth drawing.
  bool wants_frames() const { return viewers_.load(std::memory_order_relaxed) > 0; }
  /// Hands over the latest status and, if not null, the latest overlay (BGR 8-bit). Never
  /// blocks: when a server thread holds the slot, this push is dropped (counted). Allocates
  /// only when the image size changes.
  void push(const LiveStatus& status, const cv::Mat* overlay_bgr);

  LiveViewStats stats() const;
  /// Blocks until at least `n` clients wait for frames or `timeout` passes; true if they do.
  bool wait_for_viewers(int n, std::chrono::milliseconds timeout);
  /// Blocks until at least `n` frames have been written to stream clients (a client may read a
  /// frame before its server thread counts it) or `timeout` passes; true if they have.
  bool wait_for_frames_sent(uint64_t n, std::chrono::milliseconds timeout);

  struct Server;

 private:
  /// The slot: latest status and frame, guarded by mutex_; changed_ is notified after push.
  struct Slot {
    LiveStatus status;
    cv::Mat image;
    uint64_t image_version = 0;  ///< 0: no frame yet
    bool image_taken = false;    ///< a client copied this version
  };

  /// Copies the frame newer than `version` into `out`, waiting up to `timeout` for one; the
  /// new version, or 0 on timeout or shutdown.
  uint64_t take_frame(uint64_t version, cv::Mat& out, std::chrono::milliseconds timeout);
  LiveStatus status() const;
  std::string status_json() const;
  void add_viewer(int delta);
  /// Counts a frame written to a stream client and wakes the waits.
  void count_sent();

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::mutex sent_mutex_;  ///< frames_sent_ changes and wait_for_frames_sent
  std::condition_variable sent_changed_;
  Slot slot_;
  bool stopping_ = false;
  std::atomic<int> viewers_{0};
  std::atomic<uint64_t> frames_pushed_{0};
  std::atomic<uint64_t> frames_dropped_{0};
  std::atomic<uint64_t> frames_sent_{0};

  LiveViewAddress address_;
  int port_ = 0;
  std::unique_ptr<Server> server_;
  std::thread thread_;
};

}  // namespace hmc::pipeline
