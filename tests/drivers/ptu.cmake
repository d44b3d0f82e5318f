hmc_test(drivers_ptu_protocol_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/ptu_protocol_test.cc
  DEPS hmc_drivers_ptu
  TIMEOUT 30)
# The driver against the protocol-faithful simulator on a pseudo-terminal.
hmc_test(drivers_ptu_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/ptu_driver_test.cc
  DEPS hmc_drivers_ptu hmc_sim_ptu
  TIMEOUT 60)
