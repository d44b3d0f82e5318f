# hmc-eval: the comparative study of issue 7 (cue sets, filters, budgets) on recordings with
# truth.csv; runs the tracker engine in-process and writes the report (src/pipeline/eval/).
hmc_tool(hmc-eval
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-eval.cc
  DEPS hmc_pipeline_eval hmc_pipeline_tracker hmc_drivers_recording hmc_sim_synth CLI11::CLI11 fmt::fmt
       spdlog::spdlog nlohmann_json::nlohmann_json)
if(TARGET hmc-synth)
  add_dependencies(hmc-eval hmc-synth)
endif()
# hmc-score-live: scores a live run (hmc-track --live against hmc-fake-rig) against the ground
# truth of the recording the fake rig served, through its --served-log.
hmc_tool(hmc-score-live
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-score-live.cc
  DEPS hmc_pipeline_eval hmc_model CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
