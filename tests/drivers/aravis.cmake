# Aravis driver tests. The live test runs its body inside a private network namespace (it
# re-executes itself under tools/run-in-netns.sh) against two Aravis fake GigE Vision cameras.
hmc_test(drivers_aravis_unit_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/aravis_unit_test.cc
  DEPS hmc_drivers_aravis hmc_sim_fake_rig
  TIMEOUT 30)
hmc_test(drivers_aravis_live_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/aravis_live_test.cc ${CMAKE_CURRENT_LIST_DIR}/netns_main.cc
  DEPS hmc_drivers_aravis hmc_drivers_recording hmc_sim_fake_rig
  TIMEOUT 60
  LABELS netns
  SERIAL)
hmc_test(drivers_aravis_imperfect_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/aravis_imperfect_test.cc ${CMAKE_CURRENT_LIST_DIR}/netns_main.cc
  DEPS hmc_drivers_aravis hmc_sim_fake_rig
  TIMEOUT 180
  LABELS netns
  SERIAL)
