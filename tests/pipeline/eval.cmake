hmc_test(pipeline_eval_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/eval_test.cc DEPS hmc_pipeline_eval
  TIMEOUT 60)
hmc_test(pipeline_live_score_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/live_score_test.cc
         DEPS hmc_pipeline_eval hmc_pipeline_tracker hmc_drivers_recording hmc_model)
hmc_test(pipeline_benchmark_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/benchmark_test.cc
         DEPS hmc_pipeline_eval TIMEOUT 60)
hmc_test(pipeline_pose_reader_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/pose_reader_test.cc
         DEPS hmc_pipeline_eval hmc_pipeline_tracker)
