# The synthetic world as a file: hmc-synth's world.yaml renders the recording again exactly.
hmc_test(sim_synth_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/synthetic_world_test.cc
  DEPS hmc_sim_synth hmc_drivers_recording opencv_core
  TIMEOUT 120)
add_dependencies(sim_synth_test hmc-synth)
# The random-world sampler and the benchmark splits (issue 25).
hmc_test(sim_random_world_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/random_world_test.cc
  DEPS hmc_sim_synth hmc_model opencv_core
  TIMEOUT 300)
