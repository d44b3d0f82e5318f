#include "drivers/usb/serial_ports.h"

#include <grp.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <system_error>

namespace hmc::drivers {
namespace fs = std::filesystem;
namespace {

std::string read_attribute(const fs::path& file) {
  std::ifstream in(file);
  std::string value;
  std::getline(in, value);
  return value;
}

bool starts_with(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0;
}

/// The USB device (the sysfs directory with idVendor) above a tty's device, if any.
fs::path usb_device_above(fs::path dir, const fs::path& sys_root) {
  std::error_code ec;
  for (; !dir.empty() && dir != sys_root && dir != dir.root_path(); dir = dir.parent_path()) {
    if (fs::exists(dir / "idVendor", ec)) return dir;
  }
  return {};
}

std::string access_problem(const fs::path& device) {
  if (::access(device.c_str(), R_OK | W_OK) == 0) return "";
  struct stat info {};
  std::string owner = "the owning group";
  if (::stat(device.c_str(), &info) == 0) {
    if (const struct group* g = ::getgrgid(info.st_gid)) {
      owner = std::string("group '") + g->gr_name + "'";
    }
  }
  return "no read/write permission on " + device.string() + "; add the user to " + owner +
         " (e.g. sudo usermod -aG dialout $USER, then log in again)";
}

}  // namespace

std::vector<SerialPortInfo> list_serial_ports(const fs::path& dev_root, const fs::path& sys_root) {
  std::error_code ec;
  std::map<std::string, fs::path> by_id;  // tty name -> /dev/serial/by-id link
  const fs::path by_id_dir = dev_root / "serial/by-id";
  if (fs::is_directory(by_id_dir, ec)) {
    for (const auto& link : fs::directory_iterator(by_id_dir, ec)) {
      if (!link.is_symlink(ec)) continue;
      by_id[fs::read_symlink(link.path(), ec).filename().string()] = link.path();
    }
  }

  std::vector<SerialPortInfo> ports;
  const fs::path class_dir = sys_root / "class/tty";
  if (!fs::is_directory(class_dir, ec)) return ports;
  for (const auto& entry : fs::directory_iterator(class_dir, ec)) {
    const std::string name = entry.path().filename().string();
    const bool usb_serial = starts_with(name, "ttyUSB") || starts_with(name, "ttyACM");
    const bool uart = starts_with(name, "ttyS");
    if (!usb_serial && !uart) continue;
    const fs::path tty = fs::canonical(entry.path(), ec);
    if (ec) continue;
    const fs::path device_link = tty / "device";
    if (!fs::exists(device_link, ec)) continue;  // virtual tty, nothing behind it
    // Placeholder 8250 ports report UART type 0 ("unknown").
    if (uart && read_attribute(tty / "type") == "0") continue;
    const fs::path device = fs::canonical(device_link, ec);

    SerialPortInfo port;
    port.device = dev_root / name;
    if (const auto link = by_id.find(name); link != by_id.end()) port.by_id = link->second;
    const fs::path driver = device / "driver";
    if (fs::exists(driver, ec)) port.driver = fs::canonical(driver, ec).filename().string();
    if (const fs::path usb = usb_device_above(device, sys_root); !usb.empty()) {
      port.usb_id = read_attribute(usb / "idVendor") + ":" + read_attribute(usb / "idProduct");
      port.manufacturer = read_attribute(usb / "manufacturer");
      port.product = read_attribute(usb / "product");
      port.serial = read_attribute(usb / "serial");
    }
    port.access_problem = fs::exists(port.device, ec)
                              ? access_problem(port.device)
                              : port.device.string() + " has no device node; check udev";
    ports.push_back(std::move(port));
  }
  std::sort(ports.begin(), ports.end(),
            [](const auto& a, const auto& b) { return a.device < b.device; });
  return ports;
}

}  // namespace hmc::drivers
