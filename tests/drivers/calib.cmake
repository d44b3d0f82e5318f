hmc_test(drivers_calib_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/calib_test.cc
  DEPS hmc_drivers_calib
  TIMEOUT 120)
