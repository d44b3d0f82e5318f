# The tracker's runtime pieces that need no cues or filters: the real-time frame gate, latency
# histograms, the profiler and Chrome trace, RMS scoring and the run summary.
hmc_library(hmc_pipeline_runtime
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/runtime/percentiles.cc
          ${CMAKE_CURRENT_LIST_DIR}/runtime/joint_rms.cc
          ${CMAKE_CURRENT_LIST_DIR}/runtime/frame_gate.cc
          ${CMAKE_CURRENT_LIST_DIR}/runtime/profiler.cc
          ${CMAKE_CURRENT_LIST_DIR}/runtime/run_summary.cc
  DEPS hmc_core hmc_model Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
target_link_libraries(hmc_pipeline INTERFACE hmc_pipeline_runtime)
