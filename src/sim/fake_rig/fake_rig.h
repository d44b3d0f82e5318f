// A stereo head with no hardware: two GigE Vision cameras served by Aravis' own fake camera
// (real GVCP control and GVSP streaming over UDP) on two addresses, each sending the frames of
// one side of a recording or of a generated test pattern.
//
// The cameras follow what the driver sets through GenICam: region, pixel format (Mono8,
// Bayer*8, RGB8; encoded from the served BGR image), frame rate, and trigger mode (free run
// or software trigger). The two sides of a pair show the same recording frame: in free run
// the fake cameras fire just after multiples of the frame period on the real-time clock, and
// the tick number picks the frame (counted from the first tick either camera served, so a
// recording plays from its first frame when streaming starts); with the software trigger the
// cameras share a FrameClock, so fills of both cameras within a fraction of a period of each other
// (one trigger) serve the same frame and each new trigger serves the next.
//
// A camera can be made imperfect (FakeCameraFaults): its timestamps come from its own clock,
// offset from the host's real-time clock, drifting and jittery; it can skip ticks (no packet
// of that frame is sent) and lose packets (the frame arrives incomplete). The exposures stay
// on the shared ticks, as with a common hardware trigger, so a receiver that maps each
// camera's clock correctly still pairs the same tick.
//
// Run it inside a private network namespace (tools/run-in-netns.sh) where lo carries
// 127.0.0.1 and 127.0.0.2.
//
// Thread-safety: the frames are immutable while served; the Aravis camera threads read them.
// stop_camera(), start_camera() and set_packet_loss() are called from one controlling thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/config.h"

struct _ArvGvFakeCamera;
struct _ArvBuffer;

namespace hmc::sim {

/// The frames a fake rig serves, in order: BGR8 (or grey) images, all of one size.
struct ServedFrames {
  std::vector<cv::Mat> left;
  std::vector<cv::Mat> right;
};

/// Distinct, structured left/right pairs (gradients, a moving block, the frame number), so a
/// received frame identifies which one was served. Deterministic.
ServedFrames make_test_pattern_frames(int width, int height, int count);

/// How one fake camera's clock and link fall short (all zero: a perfect camera). Its clock
/// reads host real time + clock_offset_ns + clock_drift_ppm * 1e-6 * (time since the rig
/// started) + a Gaussian error of timestamp_jitter_ns per frame.
struct FakeCameraFaults {
  /// Device clock minus the host real-time clock when the rig starts, ns.
  int64_t clock_offset_ns = 0;
  /// Rate error of the device clock against the host's, ppm (+100: 100 us fast per second).
  double clock_drift_ppm = 0.0;
  /// Standard deviation of each frame timestamp's error, ns.
  double timestamp_jitter_ns = 0.0;
  /// Probability that the camera sends nothing for a tick or trigger, unitless.
  double drop_probability = 0.0;

  template <typename Archive>
  void serialize(Archive& a) {
    a("clock_offset_ns", clock_offset_ns, config::Range{-1e15, 1e15});
    a("clock_drift_ppm", clock_drift_ppm, config::Range{-1000.0, 1000.0});
    a("timestamp_jitter_ns", timestamp_jitter_ns, config::Range{0.0, 1e7});
    a("drop_probability", drop_probability, config::Range{0.0, 1.0});
  }
  /// Throws ConfigError naming the field (for faults set in code rather than loaded).
  void validate() const;
};

struct FakeRigConfig {
  /// Addresses the two cameras listen on (must be on an interface that is up).
  std::string left_address = "127.0.0.1";
  std::string right_address = "127.0.0.2";
  /// Serial numbers the cameras report.
  std::string left_serial = "LEFT01";
  std::string right_serial = "RIGHT01";
  /// Free-run frame rate until the driver sets one, Hz.
  double frame_rate_hz = 30.0;
  /// How often a camera in software-trigger mode looks for a trigger, Hz (bounds the trigger
  /// latency to one period).
  double trigger_poll_hz = 1000.0;
  /// Fraction of GVSP packets the cameras drop, to exercise loss handling, unitless.
  double packet_loss = 0.0;
  /// Size of the image the cameras send, px; 0 sends the served frames' size. A different
  /// size needs a renderer that produces it (e.g. a narrower view cut from a wider recording).
  int sensor_width = 0;
  int sensor_height = 0;
  /// What is imperfect about each camera's clock and link.
  FakeCameraFaults left_faults;
  FakeCameraFaults right_faults;
  /// Seed of the timestamp jitter and the frame drops (a function of seed, camera and frame).
  uint64_t faults_seed = 1;

  template <typename Archive>
  void serialize(Archive& a) {
    a("left_address", left_address);
    a("right_address", right_address);
    a("left_serial", left_serial);
    a("right_serial", right_serial);
    a("frame_rate_hz", frame_rate_hz, config::Range{0.1, 1000.0});
    a("trigger_poll_hz", trigger_poll_hz, config::Range{1.0, 10000.0});
    a("packet_loss", packet_loss, config::Range{0.0, 1.0});
    a("sensor_width", sensor_width, config::Range{0, 65535});
    a("sensor_height", sensor_height, config::Range{0, 65535});
    a("left_faults", left_faults);
    a("right_faults", right_faults);
    a("faults_seed", faults_seed);
  }
  void validate() const;
};

/// One fill of a fake camera, for a renderer: which camera, which served frame, and when.
struct FillInfo {
  int camera = 0;         ///< 0 left, 1 right
  std::size_t index = 0;  ///< the served frame (position in ServedFrames)
  uint64_t frame = 0;     ///< fills of this rig so far: free-run ticks or triggers since the first
  int64_t t_device_ns = 0;  ///< the timestamp the frame is sent with (camera clock), ns
};

/// Renders what a camera sends for one fill from the served frame into `out` (reused between
/// fills), which must then have the sensor size (FakeRigConfig) and the served frame's type;
/// returns false to send the served frame as it is. Called from that camera's streaming
/// thread, so it must be thread-safe across the two cameras.
using FrameRenderer =
    std::function<bool(const FillInfo& fill, const cv::Mat& served, cv::Mat& out)>;

/// The homography that turns an image taken by a camera of intrinsics `K_then` into the image
/// a camera of intrinsics `K_now` at the same centre sees after a pure rotation:
/// H = K_now R K_then^-1, with R = R_now_then mapping the earlier camera's coordinates into
/// the current camera's.
cv::Matx33d rotation_homography(const cv::Matx33d& K_now, const cv::Matx33d& R_now_then,
                                const cv::Matx33d& K_then);
/// The same camera before and after: H = K R K^-1.
cv::Matx33d rotation_homography(const cv::Matx33d& K, const cv::Matx33d& R_now_then);

/// Warps `served` by `H` into `out` of `size` (bilinear; black where the earlier view saw
/// nothing).
void warp_view(const cv::Mat& served, const cv::Matx33d& H, cv::Size size, cv::Mat& out);

/// Picks the served frame for each fill of the rig's cameras (see the file comment).
/// Thread-safe: the cameras' streaming threads call it.
class FrameClock {
 public:
  /// `window_ns`: fills closer than this belong to the same frame; keep it well below the
  /// frame period.
  explicit FrameClock(int64_t window_ns) : window_ns_(window_ns) {}
  /// The frame number for a fill of `camera` (0 or 1) stamped `t_ns`.
  uint64_t frame_for(int camera, int64_t t_ns);
  /// The number of free-run tick `tick` (a multiple of `period_ns` on the real-time clock),
  /// counted from the first tick any camera served.
  uint64_t frame_of_tick(int64_t tick, int64_t period_ns);
  /// Notes that `camera` sent free-run tick `tick`, to count the ticks both cameras sent.
  void note_sent(int camera, int64_t tick);
  /// Free-run ticks that both cameras sent (the pairs a perfect receiver could make).
  uint64_t ticks_served_by_both() const;
  /// The host real-time moment of free-run frame `frame` (as numbered by frame_of_tick), ns;
  /// -1 before the first tick. Assumes the period has not changed since.
  int64_t tick_time_ns(uint64_t frame) const;

 private:
  mutable std::mutex mutex_;
  std::array<int64_t, 2> last_tick_{-1, -1};
  int64_t first_tick_ = -1;
  int64_t period_ns_ = 0;
  uint64_t both_ = 0;
  int64_t window_ns_;
  int64_t last_t_ns_ = 0;
  uint64_t frame_ = 0;
  bool started_ = false;
  std::array<uint64_t, 2> last_frame_of_{~uint64_t{0}, ~uint64_t{0}};
};

/// One fake GigE Vision camera serving a list of frames.
class FakeGigECamera {
 public:
  /// Starts listening on `address`. `frames` must outlive the camera. Throws
  /// std::runtime_error if the address is not on an interface that is up or the GVCP port is
  /// taken.
  /// `renderer` (may be empty: serve the frames as they are) must outlive the camera.
  FakeGigECamera(const std::string& address, const std::string& serial,
                 const std::vector<cv::Mat>& frames, const FakeRigConfig& config, FrameClock& clock,
                 int camera_index, const FrameRenderer* renderer = nullptr,
                 const FakeCameraFaults& faults = {}, uint64_t faults_seed = 1,
                 int64_t faults_start_ns = 0);
  ~FakeGigECamera();
  FakeGigECamera(const FakeGigECamera&) = delete;
  FakeGigECamera& operator=(const FakeGigECamera&) = delete;

  /// Takes effect from the next frame.
  void set_packet_loss(double ratio);
  /// Frames sent so far (without those dropped).
  uint64_t frames_served() const { return served_.load(); }
  /// Ticks or triggers for which the camera sent nothing (FakeCameraFaults::drop_probability).
  uint64_t frames_dropped() const { return dropped_.load(); }
  const std::string& address() const { return address_; }
  const std::string& serial() const { return serial_; }

 private:
  static void fill(_ArvBuffer* buffer, void* self, uint32_t exposure_us, uint32_t gain,
                   uint32_t pixel_format);
  void fill_buffer(_ArvBuffer* buffer, uint32_t pixel_format);
  /// The camera's clock for a moment `real_ns` of the host real-time clock, for frame `frame`.
  int64_t device_time_ns(int64_t real_ns, uint64_t frame) const;

  std::string address_;
  std::string serial_;
  const std::vector<cv::Mat>& frames_;
  FrameClock& clock_;
  int camera_index_;
  const FrameRenderer* renderer_;
  cv::Size sensor_;
  cv::Mat rendered_;  ///< the renderer's output, reused (the camera's streaming thread only)
  FakeCameraFaults faults_;
  uint64_t faults_seed_;
  int64_t faults_start_ns_;  ///< host real time the drift counts from, ns
  std::atomic<double> packet_loss_{0.0};
  std::mutex finalizing_mutex_;  ///< orders the fills' property sets before the finalisation
  bool finalizing_ = false;
  _ArvGvFakeCamera* camera_ = nullptr;
  std::atomic<uint64_t> served_{0};
  std::atomic<uint64_t> dropped_{0};
};

/// Two fake cameras, left and right.
class FakeRig {
 public:
  /// Starts both cameras. Throws std::invalid_argument for empty or mismatched frame lists
  /// and std::runtime_error if a camera cannot listen. With a `renderer`, each fill sends what
  /// it renders from the served frame (e.g. the view of a head that turned, hmc-fake-rig --ptu).
  FakeRig(ServedFrames frames, const FakeRigConfig& config, FrameRenderer renderer = {});
  ~FakeRig();

  /// Kills camera 0 (left) or 1 (right), as if its cable were pulled. Idempotent.
  void stop_camera(int camera);
  /// Brings a stopped camera back at the same address and serial. Idempotent.
  void start_camera(int camera);
  bool running(int camera) const { return cameras_.at(camera) != nullptr; }
  void set_packet_loss(double ratio);
  uint64_t frames_served(int camera) const;
  /// Frames camera 0 or 1 dropped on purpose (FakeCameraFaults::drop_probability) since it
  /// was last started.
  uint64_t frames_dropped(int camera) const;
  /// Free-run ticks both cameras sent: on a loaded machine a fake camera can miss a tick,
  /// and no receiver can pair a frame that was never sent.
  uint64_t pairs_served() const { return clock_.ticks_served_by_both(); }
  /// When free-run frame `frame` (the FillInfo::frame of its fills) was exposed, on the host
  /// real-time clock, ns; -1 before the first tick. The truth a clock mapping is scored on.
  int64_t tick_time_ns(uint64_t frame) const { return clock_.tick_time_ns(frame); }

  const ServedFrames& frames() const { return frames_; }
  const FakeRigConfig& config() const { return config_; }

 private:
  ServedFrames frames_;
  FakeRigConfig config_;
  FrameClock clock_;
  int64_t start_real_ns_;  ///< host real time at construction, where the clocks' drift starts
  FrameRenderer renderer_;
  std::array<std::unique_ptr<FakeGigECamera>, 2> cameras_;
};

}  // namespace hmc::sim
