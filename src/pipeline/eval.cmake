# The comparative study behind hmc-eval: metrics against ground truth, the grid, its cache; the
# poses.jsonl reader every scorer uses.
hmc_library(hmc_pipeline_eval
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/eval/metrics.cc ${CMAKE_CURRENT_LIST_DIR}/eval/grid.cc
          ${CMAKE_CURRENT_LIST_DIR}/eval/report.cc ${CMAKE_CURRENT_LIST_DIR}/eval/live_score.cc
          ${CMAKE_CURRENT_LIST_DIR}/eval/benchmark.cc ${CMAKE_CURRENT_LIST_DIR}/eval/pose_reader.cc
  DEPS hmc_pipeline_runtime hmc_drivers_recording hmc_model Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json)
target_link_libraries(hmc_pipeline INTERFACE hmc_pipeline_eval)
