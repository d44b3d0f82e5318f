hmc_bench(bench_model SOURCES ${CMAKE_CURRENT_LIST_DIR}/model_bench.cc DEPS hmc_model)
