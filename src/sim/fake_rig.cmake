# The fake rig: two GigE Vision cameras served by Aravis' fake camera, for tests and
# tools/hmc-fake-rig.
hmc_library(hmc_sim_fake_rig
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/fake_rig/fake_rig.cc
          ${CMAKE_CURRENT_LIST_DIR}/fake_rig/sensor_encode.cc
  DEPS hmc_core opencv_core opencv_imgproc fmt::fmt spdlog::spdlog PkgConfig::ARAVIS)
target_link_libraries(hmc_sim INTERFACE hmc_sim_fake_rig)
