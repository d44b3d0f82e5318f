# hmc-calib (chessboard stereo calibration) and hmc-devices (cameras and PTU ports on this host).
hmc_tool(hmc-calib
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-calib.cc
  DEPS hmc_drivers_calib CLI11::CLI11 fmt::fmt yaml-cpp opencv_imgcodecs)
hmc_tool(hmc-devices
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-devices.cc
  DEPS hmc_drivers_usb PkgConfig::ARAVIS CLI11::CLI11 fmt::fmt)
