# Motion input of the synthetic world: BVH reader, skeleton maps, procedural motions, placement.
hmc_test(sim_world_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/world_bvh_test.cc
          ${CMAKE_CURRENT_LIST_DIR}/world_motion_test.cc
  DEPS hmc_sim_world hmc_drivers_recording
  TIMEOUT 120)
