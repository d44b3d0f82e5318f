hmc_test(pipeline_gaze_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/gaze_controller_test.cc
  DEPS hmc_pipeline_gaze
  TIMEOUT 30)
# The gaze loop closed over the PTU driver and the simulator on a pseudo-terminal (real time,
# about 4 s).
hmc_test(pipeline_gaze_loop_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/gaze_loop_test.cc
  DEPS hmc_pipeline_gaze hmc_drivers_ptu hmc_sim_ptu
  TIMEOUT 60)
