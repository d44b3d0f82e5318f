# The rendered synthetic stereo world: the person (smooth primitives, not the tracker's cones),
# scenes, camera effects and the z-buffer stereo renderer. Uses only the skeleton map's Point
# enum from sim/world (header only), so it builds before and without the world's library.
hmc_library(hmc_sim_render
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/render/body.cc
          ${CMAKE_CURRENT_LIST_DIR}/render/camera_effects.cc
          ${CMAKE_CURRENT_LIST_DIR}/render/renderer.cc
          ${CMAKE_CURRENT_LIST_DIR}/render/scene.cc
          ${CMAKE_CURRENT_LIST_DIR}/render/subject.cc
  DEPS hmc_core hmc_model Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs
       opencv_calib3d TBB::tbb yaml-cpp)
target_link_libraries(hmc_sim INTERFACE hmc_sim_render)
