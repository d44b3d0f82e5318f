# RecordingSource (hmc-track --record): round trip through ReplaySource.
hmc_test(drivers_recording_source_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/recording_source_test.cc
  DEPS hmc_drivers_recording
  TIMEOUT 60)
