# The tracker config's doc table, generated from the config structs' `///` lines: every key
# documented, each doc the struct's own, and the printed YAML loading back.
hmc_test(pipeline_config_doc_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/config_doc_test.cc
  DEPS hmc_pipeline_tracker
  TIMEOUT 30)
