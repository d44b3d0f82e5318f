# Live cameras through Aravis (GigE Vision, USB3 Vision): AravisCamera and the AravisStereo
# StereoSource, with their live rig configuration.
hmc_library(hmc_drivers_aravis
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/aravis/aravis_config.cc
          ${CMAKE_CURRENT_LIST_DIR}/aravis/pixel_convert.cc
          ${CMAKE_CURRENT_LIST_DIR}/aravis/clock_mapper.cc
          ${CMAKE_CURRENT_LIST_DIR}/aravis/aravis_camera.cc
          ${CMAKE_CURRENT_LIST_DIR}/aravis/aravis_stereo.cc
  DEPS hmc_core hmc_model opencv_core opencv_imgproc yaml-cpp fmt::fmt spdlog::spdlog
       Threads::Threads PkgConfig::ARAVIS)
target_link_libraries(hmc_drivers INTERFACE hmc_drivers_aravis)
