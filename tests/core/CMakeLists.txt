hmc_test(core_test SOURCES config_test.cc config_doc_test.cc data_dir_test.cc logging_test.cc DEPS hmc_core)
