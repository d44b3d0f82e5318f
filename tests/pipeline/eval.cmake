hmc_test(pipeline_eval_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/eval_test.cc DEPS hmc_pipeline_eval
  TIMEOUT 60)
