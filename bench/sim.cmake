hmc_bench(bench_sim SOURCES ${CMAKE_CURRENT_LIST_DIR}/sim_bench.cc DEPS hmc_sim_synth hmc_model)
