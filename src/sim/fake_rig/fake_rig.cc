#include "sim/fake_rig/fake_rig.h"

#include <arv.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "pf/core/random.h"
#include "sim/fake_rig/sensor_encode.h"

namespace hmc::sim {

namespace {

// Streams of pf's counter-based generator, keyed by (seed, frame, camera, stage), so a
// frame's jitter and drop do not change with how many fills a loaded machine let through.
constexpr uint32_t kJitterStage = 1;
constexpr uint32_t kDropStage = 2;

void check_fault(bool ok, const char* field, double value, const char* allowed) {
  if (!ok) {
    throw config::ConfigError(fmt::format("{} is {}; it must be {}", field, value, allowed));
  }
}

}  // namespace

ServedFrames make_test_pattern_frames(int width, int height, int count) {
  if (width <= 0 || height <= 0 || count <= 0) {
    throw std::invalid_argument("test pattern needs a positive size and frame count");
  }
  ServedFrames out;
  const int block = std::max(4, std::min(width, height) / 6);
  for (int k = 0; k < count; ++k) {
    for (int side = 0; side < 2; ++side) {
      cv::Mat image(height, width, CV_8UC3);
      for (int y = 0; y < height; ++y) {
        auto* row = image.ptr<cv::Vec3b>(y);
        for (int x = 0; x < width; ++x) {
          row[x] = cv::Vec3b(static_cast<uint8_t>(x * 3 + y * 7 + 31 * k + 101 * side),
                             static_cast<uint8_t>((x * y) / 64 + 11 * k + 37 * side),
                             static_cast<uint8_t>(y * 2 + 53 * k + 71 * side));
        }
      }
      // A block that moves with the frame number and sits further left in the right camera,
      // like a near object, and the number itself, for a person watching the stream.
      const int x0 = std::max(0, (k * 7) % std::max(1, width - block) - (side == 1 ? 8 : 0));
      const int y0 = std::max(0, height / 2 - block / 2);
      cv::rectangle(image, cv::Rect(x0, y0, std::min(block, width - x0), block),
                    cv::Scalar(255, 255, 255), cv::FILLED);
      cv::putText(image, std::to_string(k), cv::Point(4, std::min(height - 4, 24)),
                  cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(0, 0, 0), 2);
      (side == 0 ? out.left : out.right).push_back(image);
    }
  }
  return out;
}

void FakeCameraFaults::validate() const {
  check_fault(std::abs(clock_offset_ns) <= 1e15, "clock_offset_ns",
              static_cast<double>(clock_offset_ns), "within +-1e15 ns (11.6 days)");
  check_fault(std::isfinite(clock_drift_ppm) && std::abs(clock_drift_ppm) <= 1000.0,
              "clock_drift_ppm", clock_drift_ppm,
              "within +-1000 ppm (camera crystals are within +-100)");
  check_fault(std::isfinite(timestamp_jitter_ns) && timestamp_jitter_ns >= 0.0 &&
                  timestamp_jitter_ns <= 1e7,
              "timestamp_jitter_ns", timestamp_jitter_ns, "in [0, 1e7] ns");
  check_fault(std::isfinite(drop_probability) && drop_probability >= 0.0 && drop_probability <= 1.0,
              "drop_probability", drop_probability, "in [0, 1]");
}

void FakeRigConfig::validate() const {
  check_fault(std::isfinite(packet_loss) && packet_loss >= 0.0 && packet_loss <= 1.0, "packet_loss",
              packet_loss, "in [0, 1]");
  for (const auto& [name, faults] :
       {std::pair{"left_faults", &left_faults}, std::pair{"right_faults", &right_faults}}) {
    try {
      faults->validate();
    } catch (const config::ConfigError& e) {
      throw config::ConfigError(std::string(name) + "." + e.what());
    }
  }
  if (left_address == right_address) {
    throw config::ConfigError("left_address and right_address must differ (both are '" +
                              left_address + "')");
  }
  if (left_serial == right_serial) {
    throw config::ConfigError("left_serial and right_serial must differ (both are '" + left_serial +
                              "')");
  }
}

uint64_t FrameClock::frame_for(int camera, int64_t t_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool same_moment = started_ && std::abs(t_ns - last_t_ns_) <= window_ns_;
  if (!same_moment || last_frame_of_[camera] == frame_) {
    if (started_) ++frame_;
    started_ = true;
    last_t_ns_ = t_ns;
  }
  last_frame_of_[camera] = frame_;
  return frame_;
}

cv::Matx33d rotation_homography(const cv::Matx33d& K_now, const cv::Matx33d& R_now_then,
                                const cv::Matx33d& K_then) {
  return K_now * R_now_then * K_then.inv();
}

cv::Matx33d rotation_homography(const cv::Matx33d& K, const cv::Matx33d& R_now_then) {
  return rotation_homography(K, R_now_then, K);
}

void warp_view(const cv::Mat& served, const cv::Matx33d& H, cv::Size size, cv::Mat& out) {
  cv::warpPerspective(served, out, cv::Mat(H), size, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                      cv::Scalar::all(0));
}

uint64_t FrameClock::frame_of_tick(int64_t tick, int64_t period_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (first_tick_ < 0 || tick < first_tick_) first_tick_ = tick;
  period_ns_ = period_ns;
  return static_cast<uint64_t>(tick - first_tick_);
}

void FrameClock::note_sent(int camera, int64_t tick) {
  std::lock_guard<std::mutex> lock(mutex_);
  last_tick_[camera] = tick;
  if (last_tick_[1 - camera] == tick) ++both_;
}

int64_t FrameClock::tick_time_ns(uint64_t frame) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (first_tick_ < 0) return -1;
  return (first_tick_ + static_cast<int64_t>(frame)) * period_ns_;
}

uint64_t FrameClock::ticks_served_by_both() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return both_;
}

FakeGigECamera::FakeGigECamera(const std::string& address, const std::string& serial,
                               const std::vector<cv::Mat>& frames, const FakeRigConfig& config,
                               FrameClock& clock, int camera_index, const FrameRenderer* renderer,
                               const FakeCameraFaults& faults, uint64_t faults_seed,
                               int64_t faults_start_ns)
    : address_(address),
      serial_(serial),
      frames_(frames),
      clock_(clock),
      camera_index_(camera_index),
      renderer_(renderer != nullptr && *renderer ? renderer : nullptr),
      faults_(faults),
      faults_seed_(faults_seed),
      faults_start_ns_(faults_start_ns) {
  if (frames_.empty()) throw std::invalid_argument("fake camera " + serial + ": no frames");
  camera_ = arv_gv_fake_camera_new(address.c_str(), serial.c_str());
  if (camera_ == nullptr || !arv_gv_fake_camera_is_running(camera_)) {
    if (camera_ != nullptr) g_object_unref(camera_);
    throw std::runtime_error(fmt::format(
        "fake camera {}: cannot listen on {}; the address must be on an interface that is up "
        "(run inside tools/run-in-netns.sh) and its GVCP port 3956 free",
        serial, address));
  }
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(camera_);
  // The sensor is the sent image, so the driver's calibrated region fits exactly.
  const cv::Mat& first = frames_.front();
  sensor_ = cv::Size(config.sensor_width > 0 ? config.sensor_width : first.cols,
                     config.sensor_height > 0 ? config.sensor_height : first.rows);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, sensor_.width);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, sensor_.height);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, sensor_.width);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, sensor_.height);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                 static_cast<uint32_t>(1e6 / config.frame_rate_hz));
  arv_fake_camera_set_trigger_frequency(fake, config.trigger_poll_hz);
  set_packet_loss(config.packet_loss);
  g_object_set(camera_, "gvsp-lost-ratio", packet_loss_.load(), nullptr);
  arv_fake_camera_set_fill_pattern(fake, &FakeGigECamera::fill, this);
  spdlog::info("fake camera {} on {}: {} frames of {}x{}, sent as {}x{}", serial, address,
               frames_.size(), first.cols, first.rows, sensor_.width, sensor_.height);
}

FakeGigECamera::~FakeGigECamera() {
  {
    // A fill that sets the loss ratio must not touch the object while it is being finalised.
    std::lock_guard<std::mutex> lock(finalizing_mutex_);
    finalizing_ = true;
  }
  // Joins the camera's thread and closes its sockets; the fill callback is not called after.
  g_object_unref(camera_);
}

void FakeGigECamera::set_packet_loss(double ratio) {
  // The streaming thread applies it at its next fill (a dropped frame needs the ratio at 1).
  packet_loss_.store(std::clamp(ratio, 0.0, 1.0));
}

int64_t FakeGigECamera::device_time_ns(int64_t real_ns, uint64_t frame) const {
  const double drift_ns =
      static_cast<double>(real_ns - faults_start_ns_) * faults_.clock_drift_ppm * 1e-6;
  const double jitter_ns =
      faults_.timestamp_jitter_ns > 0.0
          ? faults_.timestamp_jitter_ns * pf::RandomStream(faults_seed_, frame,
                                                           static_cast<uint32_t>(camera_index_),
                                                           kJitterStage)
                                              .normal()
          : 0.0;
  return real_ns + faults_.clock_offset_ns + std::llround(drift_ns + jitter_ns);
}

void FakeGigECamera::fill(ArvBuffer* buffer, void* self, uint32_t /*exposure_us*/,
                          uint32_t /*gain*/, uint32_t pixel_format) {
  static_cast<FakeGigECamera*>(self)->fill_buffer(buffer, pixel_format);
}

void FakeGigECamera::fill_buffer(ArvBuffer* buffer, uint32_t pixel_format) {
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(camera_);
  const auto stamp = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
  uint64_t frame = 0;
  int64_t exposed_ns = stamp;
  int64_t tick = -1;
  guint32 period_us = 0;
  arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                &period_us);
  if (arv_fake_camera_is_in_free_running_mode(fake) && period_us > 0) {
    // Free-running fake cameras fire just after multiples of the period on the real-time
    // clock, which the rig's cameras share: the tick number names the frame even when a
    // loaded machine delays one camera's fill by most of a period. The frame is stamped with
    // its tick, as a sensor stamps its exposure, not with the late moment it was filled.
    const int64_t period_ns = int64_t{period_us} * 1000;
    tick = stamp / period_ns;
    frame = clock_.frame_of_tick(tick, period_ns);
    exposed_ns = tick * period_ns;
  } else {
    frame = clock_.frame_for(camera_index_, stamp);
  }
  // Aravis' sending loop, which runs right after this fill, reads the ratio for every packet:
  // a dropped frame loses all of them, so no packet of it reaches the receiver.
  const bool drop =
      faults_.drop_probability > 0.0 &&
      pf::RandomStream(faults_seed_, frame, static_cast<uint32_t>(camera_index_), kDropStage)
              .uniform_open() < faults_.drop_probability;
  {
    std::lock_guard<std::mutex> lock(finalizing_mutex_);
    if (!finalizing_) {
      g_object_set(camera_, "gvsp-lost-ratio", drop ? 1.0 : packet_loss_.load(), nullptr);
    }
  }
  if (drop) {
    dropped_.fetch_add(1);
    return;
  }
  served_.fetch_add(1);
  if (tick >= 0) clock_.note_sent(camera_index_, tick);
  arv_buffer_set_timestamp(buffer, static_cast<guint64>(device_time_ns(exposed_ns, frame)));
  const std::size_t index = static_cast<std::size_t>(frame % frames_.size());
  // Aravis 0.8.26 leaves the whole payload to the callback: width x height x bytes per pixel.
  const int width = arv_buffer_get_image_width(buffer);
  const int height = arv_buffer_get_image_height(buffer);
  const int bpp = encoded_bytes_per_pixel(pixel_format);
  auto* data = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
  const std::size_t capacity = arv_fake_camera_get_payload(fake);
  const cv::Mat* image = &frames_[index];
  if (renderer_ != nullptr) {
    const FillInfo fill{camera_index_, index, frame,
                        static_cast<int64_t>(arv_buffer_get_timestamp(buffer))};
    if ((*renderer_)(fill, frames_[index], rendered_)) {
      if (rendered_.size() == sensor_ && rendered_.type() == image->type()) {
        image = &rendered_;
      } else {
        spdlog::warn(
            "fake camera {}: the renderer made a {}x{} image for a {}x{} sensor; sending "
            "the served frame",
            serial_, rendered_.cols, rendered_.rows, sensor_.width, sensor_.height);
      }
    }
  }
  if (bpp == 0 ||
      !encode_image(*image, pixel_format, width, height, data,
                    std::min(capacity, static_cast<std::size_t>(width) * height * bpp))) {
    spdlog::warn("fake camera {}: cannot serve pixel format 0x{:08x} at {}x{}", serial_,
                 pixel_format, width, height);
  }
}

FakeRig::FakeRig(ServedFrames frames, const FakeRigConfig& config, FrameRenderer renderer)
    : frames_(std::move(frames)),
      config_(config),
      // Under half the nominal period: the two cameras' fills of one tick or trigger are a
      // few milliseconds apart, consecutive ticks a whole period.
      clock_(static_cast<int64_t>(0.45e9 / config.frame_rate_hz)),
      start_real_ns_(g_get_real_time() * 1000),
      renderer_(std::move(renderer)) {
  config_.validate();
  if (frames_.left.empty() || frames_.left.size() != frames_.right.size()) {
    throw std::invalid_argument(fmt::format(
        "fake rig: needs the same, non-zero number of left and right frames (got {} and {})",
        frames_.left.size(), frames_.right.size()));
  }
  const cv::Size size = frames_.left.front().size();
  for (std::size_t i = 0; i < frames_.left.size(); ++i) {
    if (frames_.left[i].size() != size || frames_.right[i].size() != size) {
      throw std::invalid_argument(
          fmt::format("fake rig: frame {} is not {}x{} on both sides", i, size.width, size.height));
    }
  }
  const bool resized = (config_.sensor_width > 0 && config_.sensor_width != size.width) ||
                       (config_.sensor_height > 0 && config_.sensor_height != size.height);
  if (resized && !renderer_) {
    throw std::invalid_argument(fmt::format(
        "fake rig: a {}x{} sensor serving {}x{} frames needs a renderer to make its images",
        config_.sensor_width, config_.sensor_height, size.width, size.height));
  }
  start_camera(0);
  start_camera(1);
}

FakeRig::~FakeRig() = default;

void FakeRig::stop_camera(int camera) { cameras_.at(camera).reset(); }

void FakeRig::start_camera(int camera) {
  if (cameras_.at(camera)) return;
  cameras_[camera] =
      camera == 0 ? std::make_unique<FakeGigECamera>(
                        config_.left_address, config_.left_serial, frames_.left, config_, clock_, 0,
                        &renderer_, config_.left_faults, config_.faults_seed, start_real_ns_)
                  : std::make_unique<FakeGigECamera>(
                        config_.right_address, config_.right_serial, frames_.right, config_, clock_,
                        1, &renderer_, config_.right_faults, config_.faults_seed, start_real_ns_);
}

void FakeRig::set_packet_loss(double ratio) {
  config_.packet_loss = ratio;
  for (auto& camera : cameras_) {
    if (camera) camera->set_packet_loss(ratio);
  }
}

uint64_t FakeRig::frames_served(int camera) const {
  const auto& c = cameras_.at(camera);
  return c ? c->frames_served() : 0;
}

uint64_t FakeRig::frames_dropped(int camera) const {
  const auto& c = cameras_.at(camera);
  return c ? c->frames_dropped() : 0;
}

}  // namespace hmc::sim
