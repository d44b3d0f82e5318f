hmc_library(hmc_cues_skin
  SOURCES skin/skin_model.cc skin/skin_blobs.cc skin/skin_cue.cc skin/skin_adaptation.cc
  DEPS hmc_cues_preprocess hmc_model hmc_core opencv_imgproc)
target_link_libraries(hmc_cues INTERFACE hmc_cues_skin)
