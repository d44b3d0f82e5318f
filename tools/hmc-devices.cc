// hmc-devices: what this host can see of a stereo head: GigE Vision cameras (Aravis
// discovery, a broadcast on every network interface), USB3 Vision cameras (libusb) and serial
// ports a pan-tilt unit could be on. Each section reports its own errors with what to do, and
// the others still run; the exit status is 1 if any section could not be scanned.
#include <arv.h>
#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <string>

#include "cli.h"
#include "drivers/usb/serial_ports.h"
#include "drivers/usb/usb3v_monitor.h"

namespace {

std::string or_dash(const char* text) { return text != nullptr && *text ? text : "-"; }

bool list_gige() {
  fmt::print("GigE Vision cameras (Aravis {}.{}.{} discovery):\n", arv_get_major_version(),
             arv_get_minor_version(), arv_get_micro_version());
  // USB3 Vision is listed by libusb below, with hotplug state; keep Aravis to GigE here.
  arv_disable_interface("USB3Vision");
  arv_update_device_list();
  const unsigned count = arv_get_n_devices();
  for (unsigned i = 0; i < count; ++i) {
    fmt::print("  {}  vendor {}  model {}  serial {}  address {}  mac {}\n",
               or_dash(arv_get_device_id(i)), or_dash(arv_get_device_vendor(i)),
               or_dash(arv_get_device_model(i)), or_dash(arv_get_device_serial_nbr(i)),
               or_dash(arv_get_device_address(i)), or_dash(arv_get_device_physical_id(i)));
  }
  if (count == 0) {
    fmt::print(
        "  none found: check the camera's power and link LED, that it is on the same "
        "subnet as one of this host's interfaces (or uses a link-local address), and "
        "that UDP port 3956 is not blocked\n");
  }
  arv_shutdown();
  return true;
}

bool list_usb3_vision() {
  fmt::print("USB3 Vision cameras (libusb):\n");
  try {
    hmc::drivers::Usb3VisionMonitor monitor;
    const auto devices = monitor.enumerate();
    for (const auto& d : devices) {
      fmt::print("  {}\n", d.describe());
      if (!d.access_problem.empty()) fmt::print("    warning: {}\n", d.access_problem);
      if (d.speed_mbps > 0 && d.speed_mbps < 5000) {
        fmt::print(
            "    warning: linked at {} Mbit/s; USB3 Vision needs a SuperSpeed (USB 3) "
            "port and cable for full frame rates\n",
            d.speed_mbps);
      }
    }
    if (devices.empty()) {
      fmt::print(
          "  none found: check the cable is USB 3 and the camera's power LED; "
          "'lsusb' should list it\n");
    }
    if (!monitor.hotplug_supported()) {
      fmt::print(
          "  warning: libusb has no hotplug support here; a replugged camera is only "
          "found again by polling\n");
    }
    return true;
  } catch (const std::exception& e) {
    fmt::print("  error: {}\n", e.what());
    return false;
  }
}

bool list_serial() {
  fmt::print("Serial ports (pan-tilt unit candidates):\n");
  try {
    const auto ports = hmc::drivers::list_serial_ports();
    for (const auto& p : ports) {
      std::string line = "  " + p.device.string();
      if (!p.driver.empty()) line += "  driver " + p.driver;
      if (!p.usb_id.empty()) {
        line += "  usb " + p.usb_id;
        if (!p.manufacturer.empty()) line += " " + p.manufacturer;
        if (!p.product.empty()) line += " " + p.product;
        if (!p.serial.empty()) line += " serial " + p.serial;
      }
      fmt::print("{}\n", line);
      if (!p.by_id.empty()) fmt::print("    stable name for rig.yaml: {}\n", p.by_id.string());
      if (!p.access_problem.empty()) fmt::print("    warning: {}\n", p.access_problem);
    }
    if (ports.empty()) {
      fmt::print(
          "  none found: plug the PTU's USB serial adapter in (it appears as "
          "/dev/ttyUSB* or /dev/ttyACM*), or check 'dmesg' for its driver\n");
    }
    return true;
  } catch (const std::exception& e) {
    fmt::print("  error: {}\n", e.what());
    return false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"List the cameras and pan-tilt unit ports this host can reach"};
  bool no_gige = false, no_usb = false, no_serial = false;
  app.add_flag("--no-gige", no_gige, "skip GigE Vision discovery (it broadcasts on every NIC)");
  app.add_flag("--no-usb", no_usb, "skip USB3 Vision");
  app.add_flag("--no-serial", no_serial, "skip serial ports");
  hmc::cli::exit_codes(app, {{0, "every section was scanned"},
                             {1, "a section could not be scanned (the others still ran)"},
                             {2, "bad command line"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;

  bool ok = true;
  if (!no_gige) ok = list_gige() && ok;
  if (!no_usb) ok = list_usb3_vision() && ok;
  if (!no_serial) ok = list_serial() && ok;
  return ok ? 0 : 1;
}
