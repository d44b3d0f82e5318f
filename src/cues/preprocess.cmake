hmc_library(hmc_cues_preprocess
  SOURCES preprocess/white_balance.cc preprocess/rectifier.cc preprocess/preprocessor.cc
          preprocess/motion_mask.cc
  DEPS hmc_model opencv_core opencv_imgproc opencv_calib3d)
target_link_libraries(hmc_cues INTERFACE hmc_cues_preprocess)
