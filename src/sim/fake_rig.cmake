# The fake rig: two GigE Vision cameras served by Aravis' fake camera, for tests and
# tools/hmc-fake-rig.
hmc_library(hmc_sim_fake_rig
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/fake_rig/fake_rig.cc
          ${CMAKE_CURRENT_LIST_DIR}/fake_rig/sensor_encode.cc
          ${CMAKE_CURRENT_LIST_DIR}/fake_rig/view.cc
          ${CMAKE_CURRENT_LIST_DIR}/fake_rig/pair_check.cc
  DEPS hmc_core hmc_model hmc_pf_core Eigen3::Eigen opencv_core opencv_imgproc opencv_calib3d fmt::fmt
       spdlog::spdlog PkgConfig::ARAVIS)
target_link_libraries(hmc_sim INTERFACE hmc_sim_fake_rig)
