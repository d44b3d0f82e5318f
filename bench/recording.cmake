hmc_bench(bench_recording SOURCES ${CMAKE_CURRENT_LIST_DIR}/recording_bench.cc DEPS hmc_drivers_recording hmc_sim_synth hmc_model)
