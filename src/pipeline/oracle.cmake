# The oracle of issue 6 (model floor, likelihood vs search): fits the body model to truth and
# scores it with the tracker's own cue stages. Offline diagnostics; reads truth.
hmc_library(hmc_pipeline_oracle
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/eval/oracle.cc
  DEPS hmc_pipeline_tracker hmc_pipeline_eval hmc_pipeline_runtime hmc_drivers_recording hmc_model Eigen3::Eigen
       fmt::fmt nlohmann_json::nlohmann_json opencv_imgproc)
target_link_libraries(hmc_pipeline INTERFACE hmc_pipeline_oracle)
