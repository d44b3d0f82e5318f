add_library(hmc_cues_test_scene STATIC test_scene.cc)
target_link_libraries(hmc_cues_test_scene PUBLIC hmc_cues hmc_model opencv_imgproc
                      PRIVATE hmc_warnings)

hmc_test(cues_test
  SOURCES preprocess_test.cc edge_skin_test.cc blobs3d_colour_test.cc likelihood_test.cc
          body_depth_test.cc silhouette_test.cc
  DEPS hmc_cues hmc_cues_test_scene opencv_imgproc opencv_imgcodecs opencv_calib3d TBB::tbb
  TIMEOUT 120)

hmc_test(cues_skin_adaptation_test
  SOURCES skin_adaptation_test.cc
  DEPS hmc_cues opencv_imgproc
  TIMEOUT 60)

hmc_test(cues_alloc_test
  SOURCES alloc_test.cc
  DEPS hmc_cues hmc_cues_test_scene
  TIMEOUT 60)

# The silhouette term's portable path (what targets without SSE2 compile) against the same
# one-pixel formula: silhouette.cc built into the test with HMC_SILHOUETTE_SCALAR.
hmc_test(cues_silhouette_scalar_test
  SOURCES silhouette_test.cc ${CMAKE_SOURCE_DIR}/src/cues/person/silhouette.cc
  DEPS hmc_cues
  TIMEOUT 60)
target_compile_definitions(cues_silhouette_scalar_test PRIVATE HMC_SILHOUETTE_SCALAR)
