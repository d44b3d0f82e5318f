hmc_library(hmc_cues_combined
  SOURCES combined/cues_config.cc combined/cue_likelihood.cc
  DEPS hmc_cues_edges hmc_cues_skin hmc_cues_blobs3d hmc_cues_colour hmc_cues_person hmc_cues_preprocess
       hmc_model)
target_link_libraries(hmc_cues INTERFACE hmc_cues_combined)
