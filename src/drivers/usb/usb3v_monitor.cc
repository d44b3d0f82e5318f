#include "drivers/usb/usb3v_monitor.h"

#include <libusb.h>
#include <spdlog/spdlog.h>
#include <sys/time.h>

#include <algorithm>
#include <array>
#include <cstdio>

namespace hmc::drivers {
namespace {

// USB3 Vision 1.0 class codes; Aravis' arvuvinterfaceprivate.h uses the same values.
constexpr std::uint8_t kMiscellaneousClass = 0xEF;
constexpr std::uint8_t kUsb3VisionSubclass = 0x05;
constexpr std::uint8_t kUsb3VisionControlProtocol = 0x00;

constexpr std::uint8_t kStringDescriptorType = 0x03;
constexpr std::uint16_t kEnglishUs = 0x0409;

// Some libusb errors persist (a dead context); stop rather than spin on them.
constexpr int kMaxConsecutiveEventErrors = 10;

std::string device_node(int bus, int address) {
  std::array<char, 32> node{};
  std::snprintf(node.data(), node.size(), "/dev/bus/usb/%03d/%03d", bus, address);
  return node.data();
}

int speed_mbps(int speed) {
  switch (speed) {
    case LIBUSB_SPEED_LOW:
      return 1;  // 1.5 Mbit/s, rounded down
    case LIBUSB_SPEED_FULL:
      return 12;
    case LIBUSB_SPEED_HIGH:
      return 480;
    case LIBUSB_SPEED_SUPER:
      return 5000;
    case LIBUSB_SPEED_SUPER_PLUS:
      return 10000;
    default:
      return 0;
  }
}

/// The USB3 Vision control interface of a configuration, or null if there is none.
const libusb_interface_descriptor* usb3_vision_control_interface(
    const libusb_config_descriptor& config) {
  for (int i = 0; i < config.bNumInterfaces; ++i) {
    const libusb_interface& interface = config.interface[i];
    for (int a = 0; a < interface.num_altsetting; ++a) {
      const libusb_interface_descriptor& alt = interface.altsetting[a];
      if (alt.bInterfaceClass == kMiscellaneousClass &&
          alt.bInterfaceSubClass == kUsb3VisionSubclass &&
          alt.bInterfaceProtocol == kUsb3VisionControlProtocol) {
        return &alt;
      }
    }
  }
  return nullptr;
}

/// String indices of the USB3 Vision device info descriptor,
/// the class-specific descriptor (type 0x24, subtype 0x01, 20 bytes) that follows the control
/// interface: GenCP and U3V versions, then one string index per field.
struct DeviceInfoIndices {
  std::uint8_t guid = 0;
  std::uint8_t user_defined_name = 0;
};

DeviceInfoIndices parse_device_info(const unsigned char* extra, int length) {
  constexpr unsigned char kClassSpecificType = 0x24;
  constexpr unsigned char kDeviceInfoSubtype = 0x01;
  constexpr int kDeviceInfoLength = 20;
  DeviceInfoIndices indices;
  for (int at = 0; extra != nullptr && at + 2 < length && extra[at] >= 2; at += extra[at]) {
    const unsigned char* d = extra + at;
    if (d[1] == kClassSpecificType && d[2] == kDeviceInfoSubtype && d[0] >= kDeviceInfoLength &&
        at + kDeviceInfoLength <= length) {
      indices.guid = d[11];
      indices.user_defined_name = d[18];
      break;
    }
  }
  return indices;
}

/// GET_DESCRIPTOR(STRING) on the default control pipe; returns the libusb code on failure.
int read_string(libusb_device_handle* handle, std::uint8_t index, std::uint16_t language,
                unsigned timeout_ms, std::string& out) {
  std::array<unsigned char, 255> buffer{};
  const int length = libusb_control_transfer(
      handle, LIBUSB_ENDPOINT_IN, LIBUSB_REQUEST_GET_DESCRIPTOR,
      static_cast<std::uint16_t>((kStringDescriptorType << 8) | index), language, buffer.data(),
      static_cast<std::uint16_t>(buffer.size()), timeout_ms);
  if (length < 0) return length;
  if (length < 2 || buffer[1] != kStringDescriptorType || buffer[0] > length) {
    return LIBUSB_ERROR_IO;
  }
  out.clear();
  // UTF-16LE; serials and names of cameras are ASCII, anything else becomes '?'.
  for (int i = 2; i + 1 < buffer[0]; i += 2) {
    const bool ascii = buffer[i + 1] == 0 && buffer[i] >= 0x20 && buffer[i] < 0x7F;
    out.push_back(ascii ? static_cast<char>(buffer[i]) : '?');
  }
  return 0;
}

std::string open_problem(int code, int bus, int address) {
  const std::string node = device_node(bus, address);
  switch (code) {
    case LIBUSB_ERROR_ACCESS:
      return "no permission to open " + node +
             "; install a udev rule granting access to the camera (Aravis ships aravis.rules) "
             "and replug it, or run as root";
    case LIBUSB_ERROR_NO_DEVICE:
      return node + " was unplugged while being read";
    case LIBUSB_ERROR_BUSY:
      return node + " is in use by another program; close it (e.g. a vendor viewer)";
    default:
      return "cannot open " + node + ": " + libusb_strerror(static_cast<libusb_error>(code));
  }
}

}  // namespace

std::string Usb3VisionDevice::describe() const {
  std::array<char, 16> ids{};
  std::snprintf(ids.data(), ids.size(), "%04x:%04x", vendor_id, product_id);
  std::string text = ids.data();
  if (!manufacturer.empty()) text += " " + manufacturer;
  if (!product.empty()) text += " " + product;
  text += serial.empty() ? " (serial unknown)" : " serial " + serial;
  if (!user_defined_name.empty()) text += " user id " + user_defined_name;
  text += " on bus " + std::to_string(bus) + " port " + port_path;
  if (speed_mbps > 0) text += " (" + std::to_string(speed_mbps) + " Mbit/s)";
  return text;
}

Usb3VisionMonitor::Usb3VisionMonitor(const UsbMonitorConfig& config) : config_(config) {
  const int rc = libusb_init(&context_);
  if (rc != 0) {
    context_ = nullptr;
    throw UsbError(std::string("cannot start libusb: ") +
                   libusb_strerror(static_cast<libusb_error>(rc)) +
                   "; USB cameras need /dev/bus/usb and /sys/bus/usb (in a container, pass them "
                   "through)");
  }
}

Usb3VisionMonitor::~Usb3VisionMonitor() {
  stop();
  libusb_exit(context_);
}

bool Usb3VisionMonitor::hotplug_supported() const {
  return libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0;
}

std::optional<Usb3VisionDevice> Usb3VisionMonitor::describe_if_usb3_vision(libusb_device* device) {
  libusb_device_descriptor descriptor{};
  if (libusb_get_device_descriptor(device, &descriptor) != 0) return std::nullopt;
  libusb_config_descriptor* config = nullptr;
  if (libusb_get_active_config_descriptor(device, &config) != 0 &&
      libusb_get_config_descriptor(device, 0, &config) != 0) {
    return std::nullopt;
  }
  const libusb_interface_descriptor* control = usb3_vision_control_interface(*config);
  const DeviceInfoIndices info_indices =
      control ? parse_device_info(control->extra, control->extra_length) : DeviceInfoIndices{};
  libusb_free_config_descriptor(config);
  if (control == nullptr) return std::nullopt;

  Usb3VisionDevice info;
  info.bus = libusb_get_bus_number(device);
  info.address = libusb_get_device_address(device);
  info.vendor_id = descriptor.idVendor;
  info.product_id = descriptor.idProduct;
  info.speed_mbps = speed_mbps(libusb_get_device_speed(device));
  std::array<std::uint8_t, 7> ports{};
  const int depth = libusb_get_port_numbers(device, ports.data(), static_cast<int>(ports.size()));
  info.port_path = std::to_string(info.bus);
  for (int i = 0; i < depth; ++i) {
    info.port_path += i == 0 ? '-' : '.';
    info.port_path += std::to_string(ports[static_cast<std::size_t>(i)]);
  }

  libusb_device_handle* handle = nullptr;
  const int rc = libusb_open(device, &handle);
  if (rc != 0) {
    info.access_problem = open_problem(rc, info.bus, info.address);
    return info;
  }
  const auto timeout = static_cast<unsigned>(config_.descriptor_timeout_ms);
  const std::pair<std::uint8_t, std::string*> strings[] = {
      {descriptor.iManufacturer, &info.manufacturer},
      {descriptor.iProduct, &info.product},
      {descriptor.iSerialNumber, &info.serial},
      {info_indices.guid, &info.guid},
      {info_indices.user_defined_name, &info.user_defined_name}};
  for (const auto& [index, out] : strings) {
    if (index == 0) continue;
    const int code = read_string(handle, index, kEnglishUs, timeout, *out);
    if (code != 0) {
      info.access_problem = "cannot read string descriptor " + std::to_string(index) + " of " +
                            device_node(info.bus, info.address) + ": " +
                            libusb_strerror(static_cast<libusb_error>(code)) +
                            "; the camera may still be booting: replug it or retry";
      break;
    }
  }
  libusb_close(handle);
  return info;
}

std::vector<Usb3VisionDevice> Usb3VisionMonitor::enumerate() {
  libusb_device** list = nullptr;
  const ssize_t count = libusb_get_device_list(context_, &list);
  if (count < 0) {
    throw UsbError(std::string("cannot list USB devices: ") +
                   libusb_strerror(static_cast<libusb_error>(count)) +
                   "; check that /sys/bus/usb is readable");
  }
  std::vector<Usb3VisionDevice> devices;
  for (ssize_t i = 0; i < count; ++i) {
    if (auto info = describe_if_usb3_vision(list[i])) devices.push_back(std::move(*info));
  }
  libusb_free_device_list(list, 1);
  std::sort(devices.begin(), devices.end(), [](const auto& a, const auto& b) {
    return std::pair(a.bus, a.address) < std::pair(b.bus, b.address);
  });
  return devices;
}

int Usb3VisionMonitor::on_hotplug(libusb_context*, libusb_device* device, int event, void* self) {
  auto* monitor = static_cast<Usb3VisionMonitor*>(self);
  const UsbEventKind kind =
      event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED ? UsbEventKind::kArrived : UsbEventKind::kLeft;
  // Only queue here: libusb forbids blocking I/O (reading strings) inside its callback.
  std::lock_guard lock(monitor->mutex_);
  monitor->pending_.push_back({kind, libusb_ref_device(device)});
  return 0;  // stay registered
}

void Usb3VisionMonitor::start(Callback on_event) {
  if (!hotplug_supported()) {
    throw UsbError(
        "this libusb has no hotplug support; a camera that is unplugged will not be "
        "noticed when it returns (build libusb with udev)");
  }
  if (event_thread_.joinable() || hotplug_registered_) {
    throw UsbError("Usb3VisionMonitor::start called twice");
  }
  on_event_ = std::move(on_event);
  // Device class is not filtered: USB3 Vision is told apart by its interfaces (see header).
  const int rc = libusb_hotplug_register_callback(
      context_,
      static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED |
                                        LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT),
      LIBUSB_HOTPLUG_ENUMERATE, LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY,
      LIBUSB_HOTPLUG_MATCH_ANY,
      [](libusb_context* ctx, libusb_device* device, libusb_hotplug_event event, void* self) {
        return on_hotplug(ctx, device, event, self);
      },
      this, &hotplug_handle_);
  if (rc != 0) {
    throw UsbError(std::string("cannot watch for USB hotplug: ") +
                   libusb_strerror(static_cast<libusb_error>(rc)) +
                   "; check that udev is running (/run/udev)");
  }
  hotplug_registered_ = true;
  event_thread_ = std::thread([this] { run_events(); });
  // Devices present at registration are already queued; have them handled now.
  libusb_interrupt_event_handler(context_);
}

void Usb3VisionMonitor::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  if (hotplug_registered_) {
    libusb_hotplug_deregister_callback(context_, hotplug_handle_);
    hotplug_registered_ = false;
  }
  libusb_interrupt_event_handler(context_);
  if (event_thread_.joinable()) event_thread_.join();
  std::lock_guard lock(mutex_);
  for (const auto& event : pending_) libusb_unref_device(event.device);
  pending_.clear();
}

void Usb3VisionMonitor::run_events() {
  int consecutive_errors = 0;
  for (;;) {
    std::vector<PendingEvent> batch;
    {
      std::lock_guard lock(mutex_);
      if (stopping_) return;
      batch.swap(pending_);
    }
    for (const auto& event : batch) {
      process(event);
      libusb_unref_device(event.device);
    }
    timeval timeout{config_.event_timeout_ms / 1000, (config_.event_timeout_ms % 1000) * 1000};
    const int rc = libusb_handle_events_timeout_completed(context_, &timeout, nullptr);
    if (rc == 0 || rc == LIBUSB_ERROR_INTERRUPTED) {
      consecutive_errors = 0;
    } else if (++consecutive_errors >= kMaxConsecutiveEventErrors) {
      spdlog::error(
          "USB monitor stops: libusb event handling keeps failing ({}); hotplug of "
          "USB3 Vision cameras is no longer watched",
          libusb_strerror(static_cast<libusb_error>(rc)));
      return;
    }
  }
}

void Usb3VisionMonitor::process(const PendingEvent& event) {
  Usb3VisionEvent report{.kind = event.kind, .device = {}};
  const std::pair key(static_cast<int>(libusb_get_bus_number(event.device)),
                      static_cast<int>(libusb_get_device_address(event.device)));
  if (event.kind == UsbEventKind::kArrived) {
    auto info = describe_if_usb3_vision(event.device);
    if (!info) return;
    report.device = *info;
    {
      std::lock_guard lock(mutex_);
      present_[key] = *info;
      if (!info->serial.empty()) {
        ++arrivals_[info->serial];
        last_arrival_[info->serial] = *info;
      }
    }
    arrived_.notify_all();
    spdlog::info("USB3 Vision camera arrived: {}", info->describe());
    if (!info->access_problem.empty()) spdlog::warn("USB3 Vision: {}", info->access_problem);
  } else {
    {
      std::lock_guard lock(mutex_);
      const auto found = present_.find(key);
      if (found == present_.end()) return;  // not a USB3 Vision device
      report.device = found->second;
      present_.erase(found);
    }
    spdlog::warn("USB3 Vision camera left: {}", report.device.describe());
  }
  if (on_event_) on_event_(report);
}

std::uint64_t Usb3VisionMonitor::arrivals(const std::string& serial) const {
  std::lock_guard lock(mutex_);
  const auto found = arrivals_.find(serial);
  return found == arrivals_.end() ? 0 : found->second;
}

std::optional<Usb3VisionDevice> Usb3VisionMonitor::wait_for_arrival(
    const std::string& serial, std::uint64_t seen, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  const bool arrived = arrived_.wait_for(lock, timeout, [&] {
    const auto found = arrivals_.find(serial);
    return found != arrivals_.end() && found->second > seen;
  });
  if (!arrived) return std::nullopt;
  return last_arrival_.at(serial);
}

}  // namespace hmc::drivers
