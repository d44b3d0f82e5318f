# Pan-tilt unit simulator: a protocol-faithful PTU-D46 on a pseudo-terminal (tests,
# hmc-ptu-sim, the fake rig).
hmc_library(hmc_sim_ptu
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/ptu/ptu_simulator.cc
  DEPS hmc_core Threads::Threads)
target_link_libraries(hmc_sim INTERFACE hmc_sim_ptu)
