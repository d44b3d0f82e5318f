// Usb3VisionMonitor against umockdev: a hand-written sysfs/udev description of a host with a
// Basler ace USB3 Vision camera, a UVC webcam and root hubs (tests/drivers/data/usb), real
// libusb enumerating it, and the camera's default control pipe emulated at the usbfs ioctl
// level so libusb's own URB code reads the string descriptors. Hotplug uses umockdev's udev
// uevent emulation.
//
// libumockdev-preload.so must be loaded before the process starts, so each test re-runs itself
// in a child process with LD_PRELOAD set and passes only if the child passes.
#include <gtest/gtest.h>
#include <linux/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <spawn.h>
#include <sys/wait.h>
#include <umockdev.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/usb/usb3v_monitor.h"

extern char** environ;

namespace hmc::drivers {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

const fs::path kData = fs::path(HMC_SOURCE_DIR) / "tests/drivers/data/usb";
constexpr const char* kPreload = "libumockdev-preload.so.0";
constexpr const char* kCameraSysfs = "/sys/devices/pci0000:00/0000:00:14.0/usb2/2-1";

bool under_umockdev() {
  const char* preload = std::getenv("LD_PRELOAD");
  return preload != nullptr && std::strstr(preload, "libumockdev-preload") != nullptr;
}

/// In the parent: runs the current test again in a child under libumockdev-preload, fails the
/// test if the child fails, and returns true (the caller returns). In the child: returns false.
bool rerun_under_umockdev() {
  if (under_umockdev()) return false;
  const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string filter =
      std::string("--gtest_filter=") + test->test_suite_name() + "." + test->name();
  std::vector<std::string> env{std::string("LD_PRELOAD=") + kPreload};
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "LD_PRELOAD=", 11) != 0) env.emplace_back(*e);
  }
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string self = "/proc/self/exe";
  std::string filter_arg = filter;
  char* argv[] = {self.data(), filter_arg.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv, envp.data());
  EXPECT_EQ(rc, 0) << "cannot spawn the test under umockdev: " << std::strerror(rc);
  if (rc != 0) return true;
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "the test failed under umockdev (" << kPreload << "); its output is above";
  return true;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The camera description after a re-plug: same socket, next bus address (as the kernel does).
std::string replugged_at_address(const std::string& description, int address) {
  char devnum[8];
  std::snprintf(devnum, sizeof devnum, "%03d", address);
  std::string text =
      std::regex_replace(description, std::regex("002/003"), std::string("002/") + devnum);
  text = std::regex_replace(text, std::regex("DEVNUM=003"), std::string("DEVNUM=") + devnum);
  text = std::regex_replace(text, std::regex("devnum=3\\\\n"),
                            "devnum=" + std::to_string(address) + "\\n");
  return std::regex_replace(text, std::regex("MINOR=130"),
                            "MINOR=" + std::to_string(128 + address - 1));
}

/// Only the blocks of the camera (2-1 and its interfaces), for adding it again.
std::string camera_blocks(const std::string& description) {
  std::string out;
  std::stringstream in(description);
  std::string block, line;
  auto flush = [&] {
    if (block.find("P: /devices/pci0000:00/0000:00:14.0/usb2/2-1") == 0) out += block + "\n";
    block.clear();
  };
  while (std::getline(in, line)) {
    if (line.empty()) {
      flush();
    } else {
      block += line + "\n";
    }
  }
  flush();
  return out;
}

/// The camera side of the default control pipe: answers GET_DESCRIPTOR(STRING) from the
/// camera's string table through usbfs SUBMITURB/REAPURB, as the device firmware would.
class EmulatedControlPipe {
 public:
  explicit EmulatedControlPipe(std::map<int, std::string> strings)
      : strings_(std::move(strings)), handler_(umockdev_ioctl_base_new()) {
    g_signal_connect_after(handler_, "handle-ioctl", G_CALLBACK(&EmulatedControlPipe::on_ioctl),
                           this);
  }
  ~EmulatedControlPipe() {
    for (auto& p : pending_) {
      umockdev_ioctl_data_unref(p.urb);
      umockdev_ioctl_data_unref(p.buffer);
    }
    g_object_unref(handler_);
  }
  EmulatedControlPipe(const EmulatedControlPipe&) = delete;
  EmulatedControlPipe& operator=(const EmulatedControlPipe&) = delete;

  UMockdevIoctlBase* handler() { return handler_; }
  int string_requests() {
    std::lock_guard lock(mutex_);
    return string_requests_;
  }

 private:
  struct Pending {
    UMockdevIoctlData* urb;
    UMockdevIoctlData* buffer;
  };

  static gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
    return static_cast<EmulatedControlPipe*>(self)->handle(client) ? TRUE : FALSE;
  }

  std::vector<unsigned char> descriptor(int index) {
    if (index == 0) return {4, 0x03, 0x09, 0x04};  // supported languages: English (US)
    const auto found = strings_.find(index);
    if (found == strings_.end()) return {};
    std::vector<unsigned char> d{static_cast<unsigned char>(2 + 2 * found->second.size()), 0x03};
    for (const char c : found->second) {
      d.push_back(static_cast<unsigned char>(c));
      d.push_back(0);
    }
    return d;
  }

  bool handle(UMockdevIoctlClient* client) {
    const gulong request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    std::lock_guard lock(mutex_);
    switch (request) {
      case USBDEVFS_GET_CAPABILITIES: {
        UMockdevIoctlData* caps = umockdev_ioctl_data_resolve(arg, 0, sizeof(guint32), nullptr);
        *reinterpret_cast<guint32*>(caps->data) =
            USBDEVFS_CAP_BULK_CONTINUATION | USBDEVFS_CAP_NO_PACKET_SIZE_LIM |
            USBDEVFS_CAP_REAP_AFTER_DISCONNECT | USBDEVFS_CAP_ZERO_PACKET;
        umockdev_ioctl_data_unref(caps);
        umockdev_ioctl_client_complete(client, 0, 0);
        return true;
      }
      case USBDEVFS_CLAIMINTERFACE:
      case USBDEVFS_RELEASEINTERFACE:
        umockdev_ioctl_client_complete(client, 0, 0);
        return true;
      case USBDEVFS_SUBMITURB: {
        UMockdevIoctlData* urb_data =
            umockdev_ioctl_data_resolve(arg, 0, sizeof(usbdevfs_urb), nullptr);
        auto* urb = reinterpret_cast<usbdevfs_urb*>(urb_data->data);
        if (urb->type != USBDEVFS_URB_TYPE_CONTROL || urb->buffer_length < 8) {
          umockdev_ioctl_data_unref(urb_data);
          umockdev_ioctl_client_complete(client, -1, EINVAL);  // only EP0 exists here
          return true;
        }
        UMockdevIoctlData* buffer =
            umockdev_ioctl_data_resolve(urb_data, offsetof(usbdevfs_urb, buffer),
                                        static_cast<gsize>(urb->buffer_length), nullptr);
        pending_.push_back({urb_data, buffer});
        umockdev_ioctl_client_complete(client, 0, 0);
        return true;
      }
      case USBDEVFS_REAPURB:
      case USBDEVFS_REAPURBNDELAY: {
        if (pending_.empty()) {
          umockdev_ioctl_client_complete(client, -1, EAGAIN);
          return true;
        }
        const Pending p = pending_.front();
        pending_.pop_front();
        answer(p);
        UMockdevIoctlData* pointer = umockdev_ioctl_data_resolve(arg, 0, sizeof(void*), nullptr);
        umockdev_ioctl_data_set_ptr(pointer, 0, p.urb);
        umockdev_ioctl_client_complete(client, 0, 0);
        umockdev_ioctl_data_unref(pointer);
        umockdev_ioctl_data_unref(p.buffer);
        umockdev_ioctl_data_unref(p.urb);
        return true;
      }
      case USBDEVFS_DISCARDURB:
        umockdev_ioctl_client_complete(client, -1, EINVAL);
        return true;
      default:
        return false;
    }
  }

  // Fills the URB the way the kernel does when the device answered (or stalled).
  void answer(const Pending& p) {
    auto* urb = reinterpret_cast<usbdevfs_urb*>(p.urb->data);
    unsigned char* setup = p.buffer->data;
    const int request_type = setup[0];
    const int request = setup[1];
    const int value = setup[2] | (setup[3] << 8);
    const int length = setup[6] | (setup[7] << 8);
    std::vector<unsigned char> reply;
    if (request_type == 0x80 && request == 0x06 && (value >> 8) == 0x03) {
      ++string_requests_;
      reply = descriptor(value & 0xFF);
    }
    if (reply.empty()) {
      urb->status = -EPIPE;  // stall: unknown request or string index
      urb->actual_length = 0;
      return;
    }
    const int n = std::min<int>(length, static_cast<int>(reply.size()));
    std::memcpy(setup + 8, reply.data(), static_cast<std::size_t>(n));
    urb->status = 0;
    urb->actual_length = n;
  }

  std::map<int, std::string> strings_;
  UMockdevIoctlBase* handler_;
  std::mutex mutex_;
  std::deque<Pending> pending_;
  int string_requests_ = 0;
};

std::map<int, std::string> camera_strings() {
  std::map<int, std::string> strings;
  std::ifstream in(kData / "basler_ace_strings.txt");
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) strings[std::stoi(line.substr(0, eq))] = line.substr(eq + 1);
  }
  return strings;
}

class UsbTestbed : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!under_umockdev()) return;
    testbed_ = umockdev_testbed_new();
    description_ = read_text(kData / "host_with_usb3_vision_camera.umockdev");
    ASSERT_FALSE(description_.empty());
  }
  void TearDown() override {
    pipe_.reset();
    replug_pipe_.reset();
    if (testbed_ != nullptr) g_object_unref(testbed_);
  }

  /// The whole host; the camera's EP0 is emulated at /dev/bus/usb/002/003.
  void add_host() {
    pipe_ = std::make_unique<EmulatedControlPipe>(camera_strings());
    GError* error = nullptr;
    ASSERT_TRUE(
        umockdev_testbed_attach_ioctl(testbed_, "/dev/bus/usb/002/003", pipe_->handler(), &error))
        << (error ? error->message : "");
    ASSERT_TRUE(umockdev_testbed_add_from_string(testbed_, description_.c_str(), &error))
        << (error ? error->message : "");
  }

  void unplug_camera() { umockdev_testbed_uevent(testbed_, kCameraSysfs, "remove"); }

  /// What the kernel does after the remove uevents: the camera's sysfs nodes disappear,
  /// interfaces first (umockdev removes a device's bus link only with the device itself).
  void forget_camera() {
    for (const char* interface : {"/2-1:1.0", "/2-1:1.1", "/2-1:1.2"}) {
      umockdev_testbed_remove_device(testbed_, (std::string(kCameraSysfs) + interface).c_str());
    }
    umockdev_testbed_remove_device(testbed_, kCameraSysfs);
  }

  void replug_camera(int address) {
    replug_pipe_ = std::make_unique<EmulatedControlPipe>(camera_strings());
    char node[32];
    std::snprintf(node, sizeof node, "/dev/bus/usb/002/%03d", address);
    GError* error = nullptr;
    ASSERT_TRUE(umockdev_testbed_attach_ioctl(testbed_, node, replug_pipe_->handler(), &error))
        << (error ? error->message : "");
    const std::string camera = replugged_at_address(camera_blocks(description_), address);
    ASSERT_TRUE(umockdev_testbed_add_from_string(testbed_, camera.c_str(), &error))
        << (error ? error->message : "");
  }

  UMockdevTestbed* testbed_ = nullptr;
  std::string description_;
  std::unique_ptr<EmulatedControlPipe> pipe_;
  std::unique_ptr<EmulatedControlPipe> replug_pipe_;
};

TEST_F(UsbTestbed, EnumeratesOnlyTheUsb3VisionCameraWithItsStrings) {
  if (rerun_under_umockdev()) return;
  add_host();
  Usb3VisionMonitor monitor;
  const std::vector<Usb3VisionDevice> devices = monitor.enumerate();
  // Root hubs and the UVC webcam (same 0xEF/0x02/0x01 device class) are not USB3 Vision.
  ASSERT_EQ(devices.size(), 1u);
  const Usb3VisionDevice& camera = devices[0];
  EXPECT_EQ(camera.vendor_id, 0x2676);
  EXPECT_EQ(camera.product_id, 0xba02);
  EXPECT_EQ(camera.bus, 2);
  EXPECT_EQ(camera.address, 3);
  EXPECT_EQ(camera.port_path, "2-1");
  EXPECT_EQ(camera.speed_mbps, 5000);
  EXPECT_EQ(camera.access_problem, "");
  EXPECT_EQ(camera.manufacturer, "Basler");
  EXPECT_EQ(camera.product, "acA1920-40um");
  EXPECT_EQ(camera.serial, "24281256");
  // From the USB3 Vision device info descriptor's string indices (4 and 8).
  EXPECT_EQ(camera.guid, "2676017A2D38");
  EXPECT_EQ(camera.user_defined_name, "LEFT01");
  EXPECT_GE(pipe_->string_requests(), 5);
  EXPECT_EQ(camera.describe(),
            "2676:ba02 Basler acA1920-40um serial 24281256 user id LEFT01 on bus 2 port 2-1 "
            "(5000 Mbit/s)");
}

TEST_F(UsbTestbed, CameraThatDoesNotAnswerIsListedWithTheProblemNamed) {
  if (rerun_under_umockdev()) return;
  // No emulated control pipe: the device node exists but nothing answers on it.
  GError* error = nullptr;
  ASSERT_TRUE(umockdev_testbed_add_from_string(testbed_, description_.c_str(), &error))
      << (error ? error->message : "");
  Usb3VisionMonitor monitor;
  const auto devices = monitor.enumerate();
  ASSERT_EQ(devices.size(), 1u);
  EXPECT_EQ(devices[0].vendor_id, 0x2676);  // from the cached descriptors, no I/O needed
  EXPECT_TRUE(devices[0].serial.empty());
  EXPECT_NE(devices[0].access_problem.find("/dev/bus/usb/002/003"), std::string::npos)
      << devices[0].access_problem;
  EXPECT_NE(devices[0].describe().find("serial unknown"), std::string::npos);
}

TEST_F(UsbTestbed, NoCameraOnAHostWithOnlyHubsAndAWebcam) {
  if (rerun_under_umockdev()) return;
  std::string without_camera;
  {
    std::stringstream in(description_);
    std::string line, block;
    while (std::getline(in, line)) {
      if (!line.empty()) {
        block += line + "\n";
        continue;
      }
      if (block.find("usb2/2-1") == std::string::npos) without_camera += block + "\n";
      block.clear();
    }
    if (block.find("usb2/2-1") == std::string::npos) without_camera += block;
  }
  GError* error = nullptr;
  ASSERT_TRUE(umockdev_testbed_add_from_string(testbed_, without_camera.c_str(), &error))
      << (error ? error->message : "");
  Usb3VisionMonitor monitor;
  EXPECT_TRUE(monitor.enumerate().empty());
}

TEST_F(UsbTestbed, UnplugAndReplugSignalReopen) {
  if (rerun_under_umockdev()) return;
  add_host();
  Usb3VisionMonitor monitor;
  ASSERT_TRUE(monitor.hotplug_supported());
  std::mutex mutex;
  std::vector<Usb3VisionEvent> events;
  std::condition_variable changed;
  monitor.start([&](const Usb3VisionEvent& e) {
    std::lock_guard lock(mutex);
    events.push_back(e);
    changed.notify_all();
  });
  auto wait_events = [&](std::size_t n) {
    std::unique_lock lock(mutex);
    return changed.wait_for(lock, 5s, [&] { return events.size() >= n; });
  };

  // The camera already present is reported first.
  ASSERT_TRUE(wait_events(1));
  EXPECT_EQ(events[0].kind, UsbEventKind::kArrived);
  EXPECT_EQ(events[0].device.serial, "24281256");
  const std::uint64_t seen = monitor.arrivals("24281256");
  EXPECT_EQ(seen, 1u);

  unplug_camera();
  ASSERT_TRUE(wait_events(2)) << "no departure reported after the remove uevent";
  EXPECT_EQ(events[1].kind, UsbEventKind::kLeft);
  EXPECT_EQ(events[1].device.serial, "24281256");  // named although it can no longer be read
  forget_camera();

  // Nothing has come back yet.
  EXPECT_FALSE(monitor.wait_for_arrival("24281256", seen, 50ms).has_value());

  replug_camera(4);
  const auto back = monitor.wait_for_arrival("24281256", seen, 5s);
  ASSERT_TRUE(back.has_value()) << "the re-plugged camera did not signal a reopen";
  EXPECT_EQ(back->address, 4);
  EXPECT_EQ(back->port_path, "2-1");
  EXPECT_EQ(back->product, "acA1920-40um");
  EXPECT_EQ(monitor.arrivals("24281256"), 2u);
  ASSERT_TRUE(wait_events(3));
  EXPECT_EQ(events[2].kind, UsbEventKind::kArrived);
  monitor.stop();
  // The webcam and hubs never produced events.
  EXPECT_EQ(events.size(), 3u);
}

TEST(UsbMonitorConfigTest, StrictKeysAndRanges) {
  EXPECT_THROW(config::load_string<UsbMonitorConfig>("event_timeout: 5\n"), config::ConfigError);
  EXPECT_THROW(config::load_string<UsbMonitorConfig>("event_timeout_ms: 0\n"), config::ConfigError);
  EXPECT_EQ(
      config::load_string<UsbMonitorConfig>("descriptor_timeout_ms: 250\n").descriptor_timeout_ms,
      250);
}

}  // namespace
}  // namespace hmc::drivers
