# USB3 Vision discovery and hotplug over libusb (Usb3VisionMonitor), and the serial ports a
# pan-tilt unit could be on (list_serial_ports).
hmc_library(hmc_drivers_usb
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/usb/usb3v_monitor.cc ${CMAKE_CURRENT_LIST_DIR}/usb/serial_ports.cc
  DEPS hmc_core PkgConfig::LIBUSB spdlog::spdlog Threads::Threads)
target_link_libraries(hmc_drivers INTERFACE hmc_drivers_usb)
