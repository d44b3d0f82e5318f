hmc_test(core_test SOURCES config_test.cc logging_test.cc DEPS hmc_core)
