# The bench reuses the cue tests' drawn scene (tests/cues/test_scene.*, same area).
hmc_bench(cues_bench
  SOURCES cues_bench.cc ${CMAKE_SOURCE_DIR}/tests/cues/test_scene.cc
  DEPS hmc_cues hmc_model opencv_imgproc)
target_include_directories(cues_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/cues)
