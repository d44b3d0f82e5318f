#include "drivers/aravis/aravis_camera.h"

#include <arv.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <ctime>

#include "core/clock.h"

namespace hmc::drivers {

namespace {

// Owns a GError and gives it to an Aravis call; the message is taken before it is freed.
class ErrorSlot {
 public:
  ErrorSlot() = default;
  ~ErrorSlot() { g_clear_error(&error_); }
  ErrorSlot(const ErrorSlot&) = delete;
  ErrorSlot& operator=(const ErrorSlot&) = delete;
  GError** out() {
    g_clear_error(&error_);
    return &error_;
  }
  explicit operator bool() const { return error_ != nullptr; }
  std::string message() const { return error_ ? error_->message : ""; }

 private:
  GError* error_ = nullptr;
};

// Copies and frees a string array that Aravis duplicated for us.
std::vector<std::string> take_strings(const char** strings, guint n) {
  std::vector<std::string> out;
  if (strings == nullptr) return out;
  for (guint i = 0; i < n; ++i) out.emplace_back(strings[i] ? strings[i] : "");
  g_free(strings);
  return out;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? std::string("none") : out;
}

int64_t clock_ns(clockid_t id) {
  timespec t{};
  clock_gettime(id, &t);
  return static_cast<int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

// GigE Vision 1.x block ids are 16 bits and skip 0 when they wrap.
uint64_t id_step(uint64_t last, uint64_t raw) {
  if (raw >= last) return raw - last;
  if (last <= 0xffff && last - raw > 0x8000) return raw + 0xffff - last;
  return 1;  // the device restarted its counter; count it as the next frame
}

void on_control_lost(ArvDevice* /*device*/, gpointer user_data) {
  static_cast<std::atomic<bool>*>(user_data)->store(true);
}

}  // namespace

CameraStats& CameraStats::operator+=(const CameraStats& o) {
  completed += o.completed;
  failed += o.failed;
  underruns += o.underruns;
  resent_packets += o.resent_packets;
  missing_packets += o.missing_packets;
  incomplete += o.incomplete;
  missing_frames += o.missing_frames;
  return *this;
}

AravisCamera::AravisCamera(const CameraRequest& request)
    : request_(request), label_(request.role + " camera (" + request.source.identity() + ")") {
  try {
    open();
    configure();
    start_stream();
  } catch (...) {
    if (stream_ != nullptr) g_object_unref(stream_);
    if (camera_ != nullptr) g_object_unref(camera_);
    throw;
  }
  spdlog::info("{}: {}x{} {}, packet size {} B, {} buffers of {} B", label_, width_, height_,
               pixel_format_name(format_), packet_size_, storage_.size(), payload_);
}

AravisCamera::~AravisCamera() {
  if (camera_ != nullptr && control_lost_handler_ != 0) {
    g_signal_handler_disconnect(arv_camera_get_device(camera_), control_lost_handler_);
  }
  if (camera_ != nullptr && !control_lost_.load()) {
    ErrorSlot error;
    arv_camera_stop_acquisition(camera_, error.out());
    if (error) spdlog::warn("{}: stopping acquisition failed: {}", label_, error.message());
  }
  // The stream holds references to the buffers and their memory; it goes first.
  if (stream_ != nullptr) g_object_unref(stream_);
  if (camera_ != nullptr) g_object_unref(camera_);
}

void AravisCamera::fail(const std::string& what, const std::string& detail) const {
  throw CameraError(label_ + ": " + what + (detail.empty() ? "" : ": " + detail));
}

void AravisCamera::fail_named_twice(const std::string& other_label) const {
  fail("is the same device as the " + other_label,
       "the rig names one camera twice; give each camera its own serial or address");
}

void AravisCamera::open() {
  const CameraSourceConfig& s = request_.source;
  std::unique_lock<std::mutex> lock;
  if (request_.discovery_mutex != nullptr) {
    lock = std::unique_lock<std::mutex>(*request_.discovery_mutex);
  }
  const char* protocol = s.kind == CameraKind::kGige ? "GigEVision" : "USB3Vision";
  for (const auto& other : request_.already_open) {
    // Opening a device a second time waits for its control channel; say why at once instead.
    if (!s.address.empty() && other.address == s.address) fail_named_twice(other.label);
  }
  std::string name;
  if (!s.address.empty()) {
    name = s.address;
  } else if (!s.serial.empty()) {
    // Aravis opens by device id, vendor-serial, user id or address, not by serial alone, so
    // the serial is looked up in a fresh discovery.
    arv_update_device_list();
    std::vector<std::string> seen;
    for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
      const char* serial = arv_get_device_serial_nbr(i);
      const char* proto = arv_get_device_protocol(i);
      seen.push_back(fmt::format("{} ({}, {})", serial ? serial : "?", proto ? proto : "?",
                                 arv_get_device_address(i) ? arv_get_device_address(i) : "?"));
      if (serial != nullptr && s.serial == serial && proto != nullptr &&
          std::string(proto) == protocol) {
        name = arv_get_device_id(i);
        break;
      }
    }
    if (name.empty()) {
      fail("not found",
           fmt::format("no {} camera with this serial among the {} discovered [{}]; check the "
                       "cable and power, or run hmc-devices to list the cameras",
                       protocol, seen.size(), join(seen)));
    }
  } else {
    name = s.user_id;
  }

  ErrorSlot error;
  camera_ = arv_camera_new(name.c_str(), error.out());
  if (camera_ == nullptr || error) {
    if (camera_ != nullptr) g_object_unref(camera_);
    camera_ = nullptr;
    fail("cannot open", error.message() +
                            "; check that it is powered, reachable and not held by another "
                            "program (hmc-devices lists the cameras it sees)");
  }

  if (s.kind == CameraKind::kGige && !arv_camera_is_gv_device(camera_)) {
    fail("is not a GigE Vision camera", "set kind: usb3 in its source");
  }
  if (s.kind == CameraKind::kUsb3 && !arv_camera_is_uv_device(camera_)) {
    fail("is not a USB3 Vision camera", "set kind: gige in its source");
  }
  const char* serial = arv_camera_get_device_serial_number(camera_, error.out());
  serial_ = serial != nullptr ? serial : "";
  if (!s.serial.empty() && serial_ != s.serial) {
    fail("identity mismatch", "the device found reports serial '" + serial_ + "'");
  }
  if (arv_camera_is_gv_device(camera_)) {
    GSocketAddress* remote =
        arv_gv_device_get_device_address(ARV_GV_DEVICE(arv_camera_get_device(camera_)));
    if (remote != nullptr) {
      char* text = g_inet_address_to_string(
          g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(remote)));
      address_ = text != nullptr ? text : "";
      g_free(text);
    }
    if (!s.address.empty() && address_ != s.address) {
      fail("identity mismatch", "the device answering is at " + address_);
    }
  }
  if (!s.user_id.empty() && arv_camera_is_feature_available(camera_, "DeviceUserID", error.out())) {
    const char* user_id = arv_camera_get_string(camera_, "DeviceUserID", error.out());
    if (user_id != nullptr && s.user_id != user_id) {
      fail("identity mismatch", std::string("the device found has user id '") + user_id + "'");
    }
  }
  label_ = fmt::format("{} camera (serial '{}'{}{})", request_.role, serial_,
                       address_.empty() ? "" : ", address ", address_);
  for (const auto& other : request_.already_open) {
    if (other.serial == serial_) fail_named_twice(other.label);
  }
  if (arv_camera_is_gv_device(camera_) &&
      !arv_gv_device_is_controller(ARV_GV_DEVICE(arv_camera_get_device(camera_)))) {
    fail("is controlled by another program",
         "close the other program (or wait for its heartbeat to time out) and try again");
  }
}

void AravisCamera::configure() {
  const CameraSourceConfig& s = request_.source;
  ErrorSlot error;

  // Pixel format: the configured one must be offered by the camera and converted by us.
  guint n = 0;
  const char** formats = arv_camera_dup_available_pixel_formats_as_strings(camera_, &n, nullptr);
  const std::vector<std::string> offered = take_strings(formats, n);
  if (!s.pixel_format.empty()) {
    const auto wanted = pixel_format_from_name(s.pixel_format);
    if (!wanted) {
      fail("unsupported pixel format '" + s.pixel_format + "'",
           "hmc converts " + std::string(supported_pixel_formats()) + "; the camera offers " +
               join(offered));
    }
    std::string chosen;
    for (const auto& name : offered) {
      if (pixel_format_from_name(name) == wanted) chosen = name;
    }
    if (chosen.empty()) {
      fail("does not offer pixel format '" + s.pixel_format + "'",
           "it offers " + join(offered) + "; pick one of these that hmc converts (" +
               std::string(supported_pixel_formats()) + ")");
    }
    arv_camera_set_pixel_format_from_string(camera_, chosen.c_str(), error.out());
    if (error) fail("cannot set pixel format " + chosen, error.message());
  }
  const ArvPixelFormat code = arv_camera_get_pixel_format(camera_, error.out());
  if (error) fail("cannot read the pixel format", error.message());
  const auto format = pixel_format_from_code(code);
  if (!format) {
    const char* name = arv_camera_get_pixel_format_as_string(camera_, nullptr);
    fail(std::string("unsupported pixel format '") + (name ? name : "?") + "'",
         "set source.pixel_format to one of " + std::string(supported_pixel_formats()) +
             " that the camera offers (" + join(offered) + ")");
  }
  format_ = *format;

  if (s.binning != 1) {
    if (!arv_camera_is_binning_available(camera_, error.out())) {
      fail("has no binning", "set binning: 1");
    }
    arv_camera_set_binning(camera_, s.binning, s.binning, error.out());
    if (error) fail(fmt::format("cannot set binning {}", s.binning), error.message());
  }

  const int width = s.width > 0 ? s.width : request_.default_width;
  const int height = s.height > 0 ? s.height : request_.default_height;
  if (width > 0 && height > 0) {
    gint wmin = 0, wmax = 0, hmin = 0, hmax = 0;
    arv_camera_get_width_bounds(camera_, &wmin, &wmax, nullptr);
    arv_camera_get_height_bounds(camera_, &hmin, &hmax, nullptr);
    if (wmax > 0 && (width < wmin || width > wmax || height < hmin || height > hmax)) {
      fail(fmt::format("region {}x{} does not fit", width, height),
           fmt::format("the camera allows widths {}..{} and heights {}..{}", wmin, wmax, hmin,
                       hmax));
    }
    arv_camera_set_region(camera_, s.offset_x, s.offset_y, width, height, error.out());
    if (error) {
      fail(fmt::format("cannot set region {}x{}+{}+{}", width, height, s.offset_x, s.offset_y),
           error.message() +
               fmt::format(" (widths {}..{}, heights {}..{})", wmin, wmax, hmin, hmax));
    }
  }
  gint x = 0, y = 0;
  arv_camera_get_region(camera_, &x, &y, &width_, &height_, error.out());
  if (error) fail("cannot read the region", error.message());
  if (width > 0 && (width_ != width || height_ != height)) {
    fail(fmt::format("adjusted region {}x{} to {}x{}", width, height, width_, height_),
         "choose a size that matches the camera's increments");
  }

  if (s.exposure_us) {
    if (arv_camera_is_exposure_auto_available(camera_, nullptr)) {
      arv_camera_set_exposure_time_auto(camera_, ARV_AUTO_OFF, nullptr);
    }
    arv_camera_set_exposure_time(camera_, *s.exposure_us, error.out());
    if (error) fail(fmt::format("cannot set exposure {} us", *s.exposure_us), error.message());
  }
  if (s.gain_db) {
    if (arv_camera_is_gain_auto_available(camera_, nullptr)) {
      arv_camera_set_gain_auto(camera_, ARV_AUTO_OFF, nullptr);
    }
    arv_camera_set_gain(camera_, *s.gain_db, error.out());
    if (error) fail(fmt::format("cannot set gain {} dB", *s.gain_db), error.message());
  }

  switch (request_.trigger) {
    case TriggerMode::kFreeRun:
      if (arv_camera_is_feature_available(camera_, "TriggerMode", nullptr)) {
        arv_camera_clear_triggers(camera_, error.out());
        if (error) fail("cannot switch triggers off", error.message());
      }
      if (arv_camera_is_frame_rate_available(camera_, nullptr)) {
        arv_camera_set_frame_rate(camera_, request_.frame_rate_hz, error.out());
        if (error) {
          fail(fmt::format("cannot set frame rate {} Hz", request_.frame_rate_hz), error.message());
        }
      } else {
        spdlog::warn("{}: has no frame rate control; it runs at its own rate", label_);
      }
      break;
    case TriggerMode::kSoftware:
      if (!arv_camera_is_software_trigger_supported(camera_, nullptr)) {
        fail("has no software trigger", "use sync.mode timestamp or hardware_trigger");
      }
      arv_camera_set_trigger(camera_, "Software", error.out());
      if (error) fail("cannot select the software trigger", error.message());
      break;
    case TriggerMode::kHardware: {
      arv_camera_set_trigger(camera_, s.trigger_line.c_str(), error.out());
      if (error) {
        guint count = 0;
        const char** names = arv_camera_dup_available_trigger_sources(camera_, &count, nullptr);
        const auto sources = take_strings(names, count);
        fail("cannot trigger from '" + s.trigger_line + "'",
             error.message() + "; the camera's trigger sources are " + join(sources));
      }
      break;
    }
  }

  if (arv_camera_is_gv_device(camera_)) {
    if (s.packet_size == 0) {
      arv_camera_gv_auto_packet_size(camera_, error.out());
      if (error) fail("packet size negotiation failed", error.message());
    } else {
      arv_camera_gv_set_packet_size(camera_, s.packet_size, error.out());
      if (error) fail(fmt::format("cannot set packet size {} B", s.packet_size), error.message());
    }
    packet_size_ = static_cast<int>(arv_camera_gv_get_packet_size(camera_, error.out()));
    if (s.packet_delay_ns > 0) {
      arv_camera_gv_set_packet_delay(camera_, s.packet_delay_ns, error.out());
      if (error) {
        fail(fmt::format("cannot set packet delay {} ns", s.packet_delay_ns),
             error.message() + "; set packet_delay_ns: 0 if the camera has no delay control");
      }
    }
  }
}

void AravisCamera::start_stream() {
  const CameraSourceConfig& s = request_.source;
  ErrorSlot error;
  payload_ = arv_camera_get_payload(camera_, error.out());
  if (error || payload_ == 0) fail("cannot read the payload size", error.message());
  if (arv_camera_is_gv_device(camera_)) {
    arv_camera_gv_set_stream_options(camera_, s.packet_socket
                                                  ? ARV_GV_STREAM_OPTION_NONE
                                                  : ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
  }
  stream_ = arv_camera_create_stream(camera_, nullptr, nullptr, error.out());
  if (stream_ == nullptr || error) {
    fail("cannot create the stream", error.message() +
                                         "; on GigE, check that no firewall drops UDP from "
                                         "the camera");
  }
  if (ARV_IS_GV_STREAM(stream_)) {
    const int resend = s.resend == ResendPolicy::kAlways ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS
                                                         : ARV_GV_STREAM_PACKET_RESEND_NEVER;
    g_object_set(stream_, "packet-resend", resend, nullptr);
    if (s.socket_buffer_bytes > 0) {
      g_object_set(stream_, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED,
                   "socket-buffer-size", s.socket_buffer_bytes, nullptr);
    } else {
      g_object_set(stream_, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, nullptr);
    }
  }
  storage_.resize(static_cast<std::size_t>(s.buffers));
  for (auto& memory : storage_) {
    memory.assign(payload_, 0);
    arv_stream_push_buffer(stream_, arv_buffer_new(payload_, memory.data()));
  }
  control_lost_handler_ =
      g_signal_connect(arv_camera_get_device(camera_), "control-lost",
                       reinterpret_cast<GCallback>(&on_control_lost), &control_lost_);
  arv_camera_start_acquisition(camera_, error.out());
  if (error) fail("cannot start acquisition", error.message());
}

AravisCamera::Grab AravisCamera::grab(CameraFrame& out, uint64_t timeout_us) {
  ArvBuffer* buffer = arv_stream_timeout_pop_buffer(stream_, timeout_us);
  if (buffer == nullptr) return Grab::kTimeout;
  // The buffer goes back to the stream whatever happens below.
  struct Requeue {
    ArvStream* stream;
    ArvBuffer* buffer;
    ~Requeue() { arv_stream_push_buffer(stream, buffer); }
  } requeue{stream_, buffer};

  if (arv_buffer_get_status(buffer) != ARV_BUFFER_STATUS_SUCCESS) {
    incomplete_.fetch_add(1);
    return Grab::kIncomplete;
  }
  std::size_t size = 0;
  const auto* data = static_cast<const uint8_t*>(arv_buffer_get_image_data(buffer, &size));
  const int width = arv_buffer_get_image_width(buffer);
  const int height = arv_buffer_get_image_height(buffer);
  const auto format = pixel_format_from_code(arv_buffer_get_image_pixel_format(buffer));
  if (!format) {
    fail("sent a frame in an unsupported pixel format",
         fmt::format("code 0x{:08x}; hmc converts {}", arv_buffer_get_image_pixel_format(buffer),
                     supported_pixel_formats()));
  }
  try {
    convert_to_processing(data, size, width, height, *format, out.image);
  } catch (const std::invalid_argument& e) {
    fail("sent a short frame", e.what());
  }

  const uint64_t raw_id = arv_buffer_get_frame_id(buffer);
  unwrapped_id_ = have_id_ ? unwrapped_id_ + id_step(last_raw_id_, raw_id) : raw_id;
  last_raw_id_ = raw_id;
  have_id_ = true;
  out.frame_id = unwrapped_id_;

  // Aravis stamps the arrival of the frame's first packet on the real-time clock; moved onto
  // the monotonic clock it dates the frame better than the time it was popped.
  const int64_t mono_now = monotonic_now_ns();
  const int64_t system_ns = static_cast<int64_t>(arv_buffer_get_system_timestamp(buffer));
  out.t_arrival_ns = system_ns > 0 ? system_ns + (mono_now - clock_ns(CLOCK_REALTIME)) : mono_now;
  out.t_arrival_ns = std::min(out.t_arrival_ns, mono_now);
  out.t_device_ns = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
  out.t_host_ns =
      out.t_device_ns != 0 ? clock_.update(out.t_device_ns, out.t_arrival_ns) : out.t_arrival_ns;
  return Grab::kFrame;
}

bool AravisCamera::software_trigger() {
  if (control_lost_.load()) return false;  // a command to a lost camera only waits for timeouts
  std::lock_guard<std::mutex> lock(control_mutex_);
  ErrorSlot error;
  arv_camera_software_trigger(camera_, error.out());
  if (error) {
    spdlog::warn("{}: software trigger failed: {}", label_, error.message());
    return false;
  }
  return true;
}

CameraStats AravisCamera::stats() const {
  CameraStats out;
  guint64 completed = 0, failures = 0, underruns = 0;
  arv_stream_get_statistics(stream_, &completed, &failures, &underruns);
  out.completed = completed;
  out.failed = failures;
  out.underruns = underruns;
  if (ARV_IS_GV_STREAM(stream_)) {
    guint64 resent = 0, missing = 0;
    arv_gv_stream_get_statistics(ARV_GV_STREAM(stream_), &resent, &missing);
    out.resent_packets = resent;
    out.missing_packets = missing;
    out.missing_frames = arv_stream_get_info_uint64_by_name(stream_, "n_missing_frames");
  }
  out.incomplete = incomplete_.load();
  return out;
}

}  // namespace hmc::drivers
