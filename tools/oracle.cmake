# hmc-oracle: is the error on a recording with truth the body model's, the likelihood's or the
# search's (issue 6)? Fits the model to truth and scores fit and estimate with the tracker's cues.
hmc_tool(hmc-oracle
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-oracle.cc
  DEPS hmc_pipeline_oracle hmc_pipeline_tracker CLI11::CLI11 fmt::fmt spdlog::spdlog
       nlohmann_json::nlohmann_json opencv_imgcodecs)
