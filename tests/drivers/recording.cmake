hmc_test(drivers_recording_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/recording_test.cc
  DEPS hmc_drivers_recording
  TIMEOUT 60)

hmc_test(drivers_raw_zstd_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/raw_zstd_test.cc
  DEPS hmc_drivers_recording
  TIMEOUT 60)
