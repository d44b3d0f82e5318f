# The tracker config's doc table, generated from the config structs' `///` lines: every key
# documented, each doc the struct's own, and the printed YAML loading back.
hmc_test(pipeline_config_doc_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/config_doc_test.cc
  DEPS hmc_pipeline_tracker
  TIMEOUT 30)
# docs/config.md is what hmc-track --print-config --format markdown writes now; the failure
# message gives the command that regenerates it.
add_test(NAME pipeline_config_md_current
  COMMAND ${CMAKE_COMMAND} -DTRACK=$<TARGET_FILE:hmc-track> -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_SOURCE_DIR}/cmake/check-config-md.cmake)
set_tests_properties(pipeline_config_md_current PROPERTIES TIMEOUT 60)
