// list_serial_ports on a copy of the sysfs layout Linux gives an FTDI adapter (ttyUSB0), a CDC
// ACM device (ttyACM0), a real 16550A UART (ttyS0) and a placeholder 8250 port (ttyS1), with
// udev's /dev/serial/by-id link. Paths and link shapes are those of a Debian 6.1 kernel.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "drivers/usb/serial_ports.h"

namespace hmc::drivers {
namespace {
namespace fs = std::filesystem;

void write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text << "\n";
}

/// A relative symlink, as sysfs and udev make them.
void link(const fs::path& target, const fs::path& at) {
  fs::create_directories(at.parent_path());
  fs::create_directories(target);
  fs::create_symlink(fs::relative(target, at.parent_path()), at);
}

class SerialTree : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("hmc_serial_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    const fs::path sys = root_ / "sys";
    const fs::path dev = root_ / "dev";
    const fs::path xhci = sys / "devices/pci0000:00/0000:00:14.0/usb1";
    fs::create_directories(sys / "bus/usb-serial/drivers/ftdi_sio");
    fs::create_directories(sys / "bus/usb/drivers/cdc_acm");
    fs::create_directories(sys / "bus/pnp/drivers/serial");
    fs::create_directories(sys / "bus/platform/drivers/serial8250");

    // FTDI FT232R on 1-2: usb device / interface / usb-serial port / tty.
    const fs::path ftdi = xhci / "1-2";
    write(ftdi / "idVendor", "0403");
    write(ftdi / "idProduct", "6001");
    write(ftdi / "manufacturer", "FTDI");
    write(ftdi / "product", "FT232R USB UART");
    write(ftdi / "serial", "A10K4XYZ");
    const fs::path port = ftdi / "1-2:1.0/ttyUSB0";
    fs::create_directories(port / "tty/ttyUSB0");
    link(sys / "bus/usb-serial/drivers/ftdi_sio", port / "driver");
    link(port, port / "tty/ttyUSB0/device");
    link(port / "tty/ttyUSB0", sys / "class/tty/ttyUSB0");

    // CDC ACM device on 1-3: tty under the interface.
    const fs::path acm = xhci / "1-3";
    write(acm / "idVendor", "2341");
    write(acm / "idProduct", "0043");
    write(acm / "manufacturer", "Arduino (www.arduino.cc)");
    write(acm / "product", "Arduino Uno");
    write(acm / "serial", "75830333238351F0E1A1");
    fs::create_directories(acm / "1-3:1.0/tty/ttyACM0");
    link(sys / "bus/usb/drivers/cdc_acm", acm / "1-3:1.0/driver");
    link(acm / "1-3:1.0", acm / "1-3:1.0/tty/ttyACM0/device");
    link(acm / "1-3:1.0/tty/ttyACM0", sys / "class/tty/ttyACM0");

    // A real 16550A on the PNP bus and a placeholder port of the 8250 platform driver.
    write(sys / "devices/pnp0/00:04/tty/ttyS0/type", "4");
    link(sys / "bus/pnp/drivers/serial", sys / "devices/pnp0/00:04/driver");
    link(sys / "devices/pnp0/00:04", sys / "devices/pnp0/00:04/tty/ttyS0/device");
    link(sys / "devices/pnp0/00:04/tty/ttyS0", sys / "class/tty/ttyS0");
    write(sys / "devices/platform/serial8250/tty/ttyS1/type", "0");
    link(sys / "devices/platform/serial8250", sys / "devices/platform/serial8250/tty/ttyS1/device");
    link(sys / "devices/platform/serial8250/tty/ttyS1", sys / "class/tty/ttyS1");

    // A virtual console: no device behind it.
    fs::create_directories(sys / "devices/virtual/tty/tty1");
    link(sys / "devices/virtual/tty/tty1", sys / "class/tty/tty1");

    for (const char* node : {"ttyUSB0", "ttyACM0", "ttyS0", "ttyS1", "tty1"}) {
      write(dev / node, "");
    }
    fs::permissions(dev / "ttyACM0", fs::perms::none);
    fs::create_directories(dev / "serial/by-id");
    fs::create_symlink("../../ttyUSB0",
                       dev / "serial/by-id/usb-FTDI_FT232R_USB_UART_A10K4XYZ-if00-port0");
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

TEST_F(SerialTree, ListsUsbAdaptersAndRealUartsOnly) {
  const auto ports = list_serial_ports(root_ / "dev", root_ / "sys");
  ASSERT_EQ(ports.size(), 3u);  // not the placeholder ttyS1, not the console tty1
  EXPECT_EQ(ports[0].device, root_ / "dev/ttyACM0");
  EXPECT_EQ(ports[1].device, root_ / "dev/ttyS0");
  EXPECT_EQ(ports[2].device, root_ / "dev/ttyUSB0");

  const SerialPortInfo& ftdi = ports[2];
  EXPECT_EQ(ftdi.driver, "ftdi_sio");
  EXPECT_EQ(ftdi.usb_id, "0403:6001");
  EXPECT_EQ(ftdi.product, "FT232R USB UART");
  EXPECT_EQ(ftdi.serial, "A10K4XYZ");
  EXPECT_EQ(ftdi.by_id.filename(), "usb-FTDI_FT232R_USB_UART_A10K4XYZ-if00-port0");

  const SerialPortInfo& acm = ports[0];
  EXPECT_EQ(acm.driver, "cdc_acm");
  EXPECT_EQ(acm.usb_id, "2341:0043");
  EXPECT_TRUE(acm.by_id.empty());

  const SerialPortInfo& uart = ports[1];
  EXPECT_EQ(uart.driver, "serial");
  EXPECT_TRUE(uart.usb_id.empty());
}

TEST_F(SerialTree, PermissionProblemNamesThePortAndTheFix) {
  if (::geteuid() == 0) {
    // root passes access(2) on any mode; check the accessible case instead.
    const auto ports = list_serial_ports(root_ / "dev", root_ / "sys");
    ASSERT_FALSE(ports.empty());
    EXPECT_EQ(ports[0].access_problem, "");
    return;
  }
  const auto ports = list_serial_ports(root_ / "dev", root_ / "sys");
  ASSERT_FALSE(ports.empty());
  EXPECT_NE(ports[0].access_problem.find("ttyACM0"), std::string::npos);
  EXPECT_NE(ports[0].access_problem.find("usermod"), std::string::npos);
}

TEST(SerialPorts, MissingSysfsGivesAnEmptyList) {
  EXPECT_TRUE(list_serial_ports("/nonexistent/dev", "/nonexistent/sys").empty());
}

}  // namespace
}  // namespace hmc::drivers
