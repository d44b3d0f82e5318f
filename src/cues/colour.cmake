hmc_library(hmc_cues_colour
  SOURCES colour/colour_cue.cc
  DEPS hmc_cues_preprocess hmc_model opencv_core)
target_link_libraries(hmc_cues INTERFACE hmc_cues_colour)
