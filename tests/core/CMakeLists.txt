hmc_test(core_test SOURCES config_test.cc config_doc_test.cc data_dir_test.cc files_test.cc logging_test.cc
          rounding_test.cc
  DEPS hmc_core)
# The build step that reads the config structs' `///` lines (tools/gen-config-docs.py).
add_test(NAME core_gen_config_docs_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/gen_config_docs_test.py
          ${CMAKE_SOURCE_DIR}/tools/gen-config-docs.py)
set_tests_properties(core_gen_config_docs_test PROPERTIES TIMEOUT 60)
