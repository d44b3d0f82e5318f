hmc_library(hmc_cues_edges
  SOURCES edges/edge_cue.cc
  DEPS hmc_cues_preprocess hmc_model opencv_imgproc)
target_link_libraries(hmc_cues INTERFACE hmc_cues_edges)
