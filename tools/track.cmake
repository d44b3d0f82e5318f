# hmc-track: the product (issue 6).
hmc_tool(hmc-track
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-track.cc
  DEPS hmc_pipeline_tracker hmc_drivers_recording hmc_drivers_aravis CLI11::CLI11 fmt::fmt
       spdlog::spdlog)
