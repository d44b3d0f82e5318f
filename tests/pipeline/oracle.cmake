# The oracle: a run's poses read back, and the tracker's skin adaptation replayed (the truth fit
# itself, model/joint_fit.h, is tested with the model).
hmc_test(pipeline_oracle_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/oracle_test.cc
  DEPS hmc_pipeline_oracle hmc_model
  TIMEOUT 120)
# The adaptation replay runs the oracle on a short sequence from hmc-synth.
if(TARGET hmc-synth)
  add_dependencies(pipeline_oracle_test hmc-synth)
endif()
