// Serial ports that could reach a pan-tilt unit: USB serial adapters (/dev/ttyUSB*, ttyACM*)
// with their USB identity, the stable /dev/serial/by-id names udev gives them, and on-board
// UARTs (/dev/ttyS*) that really exist (sysfs `type` not 0; Linux creates placeholder ttyS
// nodes for every possible 8250 port). Thread-safety: reentrant; reads the filesystem only.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace hmc::drivers {

struct SerialPortInfo {
  std::filesystem::path device;  ///< e.g. /dev/ttyUSB0
  std::filesystem::path by_id;   ///< stable /dev/serial/by-id link to it; empty if none
  std::string driver;            ///< kernel driver, e.g. ftdi_sio, cdc_acm, serial8250
  std::string usb_id;            ///< "0403:6001" for a USB adapter; empty otherwise
  std::string manufacturer;      ///< USB strings of the adapter; empty if not USB
  std::string product;
  std::string serial;
  /// Why this user cannot open it (permissions) with what to do; empty when accessible.
  std::string access_problem;
};

/// Lists candidate ports, sorted by device name. `dev_root` and `sys_root` replace /dev and
/// /sys (for tests on a copied tree); device paths in the result stay under `dev_root`.
std::vector<SerialPortInfo> list_serial_ports(const std::filesystem::path& dev_root = "/dev",
                                              const std::filesystem::path& sys_root = "/sys");

}  // namespace hmc::drivers
