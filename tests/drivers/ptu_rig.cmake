# The `ptu:` section of a live rig.yaml, and frames stamped with pan/tilt against the PTU
# simulator on a pseudo-terminal.
hmc_test(drivers_ptu_rig_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/ptu_rig_test.cc
  DEPS hmc_drivers_ptu hmc_sim_ptu hmc_model
  TIMEOUT 60)
