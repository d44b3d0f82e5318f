# Chessboard calibration of one camera or a stereo pair into rig.yaml (tools/hmc-calib).
hmc_library(hmc_drivers_calib
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/calib/image_pairs.cc
          ${CMAKE_CURRENT_LIST_DIR}/calib/stereo_calibrator.cc
  DEPS hmc_core hmc_model opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
target_link_libraries(hmc_drivers INTERFACE hmc_drivers_calib)
