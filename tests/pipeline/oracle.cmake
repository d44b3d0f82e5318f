# The oracle's truth fit: joints made by the body model are fitted back to the state.
hmc_test(pipeline_oracle_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/oracle_test.cc
  DEPS hmc_pipeline_oracle hmc_model
  TIMEOUT 60)
