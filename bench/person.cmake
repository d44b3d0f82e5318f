# Per-frame cost of the colour-free person detector (issue 26) on a rendered person.
hmc_bench(person_bench
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/person_bench.cc
  DEPS hmc_cues_person hmc_cues_preprocess hmc_sim_synth hmc_model opencv_calib3d)
