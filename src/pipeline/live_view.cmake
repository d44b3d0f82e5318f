# --http: the read-only live view (overlay as MJPEG, status.json), served by cpp-httplib on its
# own threads; the tracker hands it frames through a latest-wins slot.
hmc_library(hmc_pipeline_live_view
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/live_view/live_view.cc
  DEPS hmc_model PkgConfig::CPPHTTPLIB opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json
       spdlog::spdlog fmt::fmt Threads::Threads)
target_link_libraries(hmc_pipeline INTERFACE hmc_pipeline_live_view)
