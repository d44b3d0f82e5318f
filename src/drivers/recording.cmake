# Recorded streams: the directory format of DESIGN.md ("Recording format"), written by Recorder
# and replayed by ReplaySource; RecordingSource records what a live source delivers.
hmc_library(hmc_drivers_recording
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/recording/csv.cc
          ${CMAKE_CURRENT_LIST_DIR}/recording/frames_csv.cc
          ${CMAKE_CURRENT_LIST_DIR}/recording/truth_csv.cc
          ${CMAKE_CURRENT_LIST_DIR}/recording/raw_zstd.cc
          ${CMAKE_CURRENT_LIST_DIR}/recording/recorder.cc
          ${CMAKE_CURRENT_LIST_DIR}/recording/replay_source.cc
          ${CMAKE_CURRENT_LIST_DIR}/recording/recording_source.cc
  DEPS hmc_core hmc_model Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs yaml-cpp
       fmt::fmt spdlog::spdlog Threads::Threads PkgConfig::ZSTD)
target_link_libraries(hmc_drivers INTERFACE hmc_drivers_recording)
