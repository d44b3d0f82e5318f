// USB3 Vision discovery and hotplug over libusb. A USB3 Vision camera is recognised by its
// control interface (class 0xEF miscellaneous, subclass 0x05 USB3 Vision, protocol 0x00
// control, as in USB3 Vision 1.0 and the triple Aravis' arvuvinterfaceprivate.h checks); the
// device-level triple 0xEF/0x02/0x01 only says "interface association" and is shared with
// webcams and other composite devices.
//
// The monitor reports arrivals and departures on its own event thread and counts arrivals per
// serial number, so a camera driver that lost a camera can block until it is plugged back in
// and reopen it at once. libusb error codes stop here: failures become UsbError with the device
// and what to do. Thread-safety: every public member may be called from any thread; callbacks
// run on the monitor's event thread, one at a time, and must not call stop() or the destructor.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/config.h"

struct libusb_context;
struct libusb_device;

namespace hmc::drivers {

/// libusb could not be initialised or does not offer what was asked (hotplug).
class UsbError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct UsbMonitorConfig {
  /// Longest wait inside libusb's event handling before the event thread checks for shutdown,
  /// ms (shutdown also interrupts it at once; this bounds the worst case).
  int event_timeout_ms = 500;
  /// Time allowed for reading one string descriptor (serial, names) from a device, ms.
  int descriptor_timeout_ms = 1000;

  template <typename Archive>
  void serialize(Archive& a) {
    a("event_timeout_ms", event_timeout_ms, config::Range{10, 10000});
    a("descriptor_timeout_ms", descriptor_timeout_ms, config::Range{10, 10000});
  }
};

struct Usb3VisionDevice {
  int bus = 0;            ///< USB bus number
  int address = 0;        ///< address on the bus; a new one every time the device is plugged
  std::string port_path;  ///< bus and hub ports, e.g. "2-1.4": stable for one socket
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string manufacturer;  ///< string descriptors; empty when they could not be read
  std::string product;
  std::string serial;
  /// GenICam DeviceUserID from the USB3 Vision device info descriptor: a name the user wrote
  /// into the camera ("LEFT01") to tell cameras apart; empty if unset or unreadable.
  std::string user_defined_name;
  /// Device GUID from the same descriptor: 4 characters of vendor, 8 unique ones.
  std::string guid;
  /// Why the strings could not be read (no permission...), with what to do; empty if read.
  std::string access_problem;
  int speed_mbps = 0;  ///< negotiated link speed, Mbit/s (5000 SuperSpeed); 0 unknown

  /// "2676:ba02 Basler acA1920-40um serial 24281256 user id LEFT01 on bus 2 port 2-1
  /// (5000 Mbit/s)".
  std::string describe() const;
};

enum class UsbEventKind { kArrived, kLeft };

struct Usb3VisionEvent {
  UsbEventKind kind = UsbEventKind::kArrived;
  Usb3VisionDevice device;  ///< for kLeft, what was known when the device arrived
};

class Usb3VisionMonitor {
 public:
  using Callback = std::function<void(const Usb3VisionEvent&)>;

  /// Creates a private libusb context; throws UsbError when libusb cannot start (for example
  /// no /dev/bus/usb in a container).
  explicit Usb3VisionMonitor(const UsbMonitorConfig& config = {});
  ~Usb3VisionMonitor();
  Usb3VisionMonitor(const Usb3VisionMonitor&) = delete;
  Usb3VisionMonitor& operator=(const Usb3VisionMonitor&) = delete;

  /// The USB3 Vision devices connected now, in bus/address order. Opens each briefly to read
  /// its strings; a device that cannot be opened is still listed, with access_problem set.
  std::vector<Usb3VisionDevice> enumerate();

  /// True when this libusb can deliver hotplug events (Linux with udev or netlink).
  bool hotplug_supported() const;

  /// Starts watching: devices already present are reported as arrivals first, then every
  /// arrival and departure, to `on_event` (may be empty) on the event thread. Throws UsbError
  /// if hotplug is not supported or start() was already called.
  void start(Callback on_event);

  /// Stops the event thread; idempotent. The destructor calls it.
  void stop();

  /// Arrivals of the camera with this serial seen since start() (count).
  std::uint64_t arrivals(const std::string& serial) const;

  /// Blocks until arrivals(serial) exceeds `seen` or `timeout` passes; returns the device that
  /// arrived, or nullopt on timeout. A driver that lost a camera records arrivals() at that
  /// moment, then waits here to reopen as soon as the camera is back.
  std::optional<Usb3VisionDevice> wait_for_arrival(const std::string& serial, std::uint64_t seen,
                                                   std::chrono::milliseconds timeout) const;

 private:
  struct PendingEvent {
    UsbEventKind kind;
    libusb_device* device;  // referenced; released after processing
  };

  static int on_hotplug(libusb_context* ctx, libusb_device* device, int event, void* self);
  void run_events();
  void process(const PendingEvent& event);
  std::optional<Usb3VisionDevice> describe_if_usb3_vision(libusb_device* device);

  UsbMonitorConfig config_;
  libusb_context* context_ = nullptr;
  Callback on_event_;
  int hotplug_handle_ = 0;
  bool hotplug_registered_ = false;

  mutable std::mutex mutex_;
  mutable std::condition_variable arrived_;
  std::vector<PendingEvent> pending_;
  std::map<std::pair<int, int>, Usb3VisionDevice> present_;  // by (bus, address)
  std::map<std::string, std::uint64_t> arrivals_;            // by serial
  std::map<std::string, Usb3VisionDevice> last_arrival_;     // by serial
  bool stopping_ = false;

  std::thread event_thread_;
};

}  // namespace hmc::drivers
