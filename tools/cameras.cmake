# Camera tools: the fake GigE Vision rig (run it with tools/run-in-netns.sh).
hmc_tool(hmc-fake-rig
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-fake-rig.cc
  DEPS hmc_sim_fake_rig hmc_sim_ptu hmc_sim_synth hmc_drivers_aravis hmc_drivers_recording hmc_model
       hmc_core CLI11::CLI11
       yaml-cpp
       spdlog::spdlog PkgConfig::ARAVIS)
