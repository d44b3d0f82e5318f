# A synthetic recording's whole world (motion, placement, subject, scene, render settings,
# seed) as one config, and the renderer built from it: hmc-synth writes it as world.yaml,
# hmc-fake-rig --ptu renders it again at the simulated head's angles.
hmc_library(hmc_sim_synth
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/synth/synthetic_world.cc
          ${CMAKE_CURRENT_LIST_DIR}/synth/random_world.cc
  DEPS hmc_core hmc_model hmc_sim_render hmc_sim_world)
target_link_libraries(hmc_sim INTERFACE hmc_sim_synth)
