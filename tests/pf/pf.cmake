# Tests of the particle filters: core, Sobol QMC, and every filter on toy likelihoods.
hmc_test(pf_test
  SOURCES
    random_test.cc
    sobol_test.cc
    resampling_test.cc
    estimate_test.cc
    filter_config_test.cc
    filter_test.cc
  DEPS hmc_pf TBB::tbb
  TIMEOUT 120)
hmc_test(pf_alloc_test SOURCES filter_alloc_test.cc DEPS hmc_pf TBB::tbb)
# hmc's SIR and Orocos BFL's bootstrap filter against the Kalman filter, where BFL is installed
# (the same guard as bench/pf.cmake).
if(TARGET PkgConfig::OROCOS_BFL)
  hmc_test(pf_bfl_test SOURCES bfl_kalman_test.cc DEPS hmc_pf TBB::tbb PkgConfig::OROCOS_BFL)
  target_include_directories(pf_bfl_test PRIVATE ${CMAKE_SOURCE_DIR}/bench)
endif()
