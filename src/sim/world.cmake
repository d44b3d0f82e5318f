# The synthetic world's motion input: BVH reader, skeleton maps, procedural motions, placement.
hmc_library(hmc_sim_world
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/world/bvh.cc
          ${CMAKE_CURRENT_LIST_DIR}/world/skeleton_map.cc
          ${CMAKE_CURRENT_LIST_DIR}/world/procedural.cc
          ${CMAKE_CURRENT_LIST_DIR}/world/motion.cc
  DEPS hmc_core hmc_model Eigen3::Eigen yaml-cpp)
target_link_libraries(hmc_sim INTERFACE hmc_sim_world)
