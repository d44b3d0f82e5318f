hmc_test(sim_ptu_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/ptu_simulator_test.cc
  DEPS hmc_sim_ptu
  TIMEOUT 60)
