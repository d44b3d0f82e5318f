# hmc-ptu (bench tool for a pan-tilt unit) and hmc-ptu-sim (the PTU-D46 simulator on a pty).
hmc_tool(hmc-ptu
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-ptu.cc
  DEPS hmc_drivers_ptu CLI11::CLI11 fmt::fmt)
hmc_tool(hmc-ptu-sim
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-ptu-sim.cc
  DEPS hmc_sim_ptu CLI11::CLI11 fmt::fmt)
