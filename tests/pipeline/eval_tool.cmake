# hmc-eval as a process on a tiny generated recording: report, cache reuse, shards.
hmc_test(pipeline_eval_tool_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/eval_tool_test.cc
  DEPS fmt::fmt
  TIMEOUT 180)
add_dependencies(pipeline_eval_tool_test hmc-eval)
if(TARGET hmc-synth)
  add_dependencies(pipeline_eval_tool_test hmc-synth)
endif()
