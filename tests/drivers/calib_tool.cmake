# hmc-calib as a program: ROS camera_info files out of a calibration and back in (--from-ros).
hmc_test(drivers_calib_tool_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/calib_tool_test.cc
  DEPS hmc_model
  TIMEOUT 120)
add_dependencies(drivers_calib_tool_test hmc-calib)
