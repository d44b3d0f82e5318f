# Particle-filter benchmarks: filter step overhead per particle, thread scaling, Sobol.
hmc_bench(pf_bench SOURCES pf_bench.cc DEPS hmc_pf TBB::tbb)
# Side by side with Orocos BFL (Debian liborocos-bfl-dev), a benchmark-only dependency.
if(TARGET PkgConfig::OROCOS_BFL)
  hmc_bench(pf_bfl_bench SOURCES pf_bfl_bench.cc DEPS hmc_pf TBB::tbb PkgConfig::OROCOS_BFL)
endif()
