# The particle filters: core (particle set, random streams, resampling, estimates), randomised
# Sobol QMC, and the six filters behind one interface.
hmc_library(hmc_pf_core
  SOURCES
    core/random.cc
    core/particle_set.cc
    core/resampling.cc
    core/state_space.cc
    core/estimate.cc
    core/lock_test.cc
    qmc/sobol.cc
    qmc/sobol_directions.cc
    filters/filter_config.cc
    filters/likelihood.cc
    filters/filter.cc
  DEPS hmc_core hmc_model Eigen3::Eigen TBB::tbb)
target_link_libraries(hmc_pf INTERFACE hmc_pf_core)
