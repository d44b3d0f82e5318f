# Renderer tests, and an end-to-end run of hmc-synth read back through ReplaySource.
hmc_test(sim_render_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/render_test.cc
  DEPS hmc_sim_render hmc_sim_world TBB::tbb opencv_calib3d opencv_imgproc
  TIMEOUT 120)
# The person's look for random worlds: head size, bald, glasses, jacket, a held object.
hmc_test(sim_render_person_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/render_person_test.cc
  DEPS hmc_sim_render hmc_sim_world TBB::tbb opencv_calib3d opencv_imgproc
  TIMEOUT 120)
hmc_test(sim_render_tool_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/render_tool_test.cc
  DEPS hmc_drivers_recording hmc_model opencv_calib3d opencv_imgproc
  TIMEOUT 120)
add_dependencies(sim_render_tool_test hmc-synth)
