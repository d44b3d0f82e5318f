# The closed loop with no hardware: hmc-fake-rig --ptu (fake GigE cameras + PTU simulator on a
# pty) and hmc-track --live, as processes, in a private network namespace (the test re-executes
# itself under tools/run-in-netns.sh). Real time, about 70 s.
hmc_test(pipeline_live_loop_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/live_loop_test.cc
  DEPS hmc_drivers_recording hmc_model hmc_pipeline_eval hmc_sim_fake_rig hmc_sim_synth opencv_core
       opencv_imgproc opencv_calib3d
       nlohmann_json::nlohmann_json
  TIMEOUT 300
  LABELS netns
  SERIAL)
add_dependencies(pipeline_live_loop_test hmc-track hmc-fake-rig hmc-ptu)
if(TARGET hmc-synth)
  add_dependencies(pipeline_live_loop_test hmc-synth)
endif()
