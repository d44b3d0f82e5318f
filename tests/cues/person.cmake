# The colour-free person detector (issue 26) on rendered scenes.
hmc_test(cues_person_test
  SOURCES person_detector_test.cc
  DEPS hmc_cues_person hmc_cues_preprocess hmc_sim_synth opencv_calib3d
  TIMEOUT 120)
