hmc_test(model_test
  SOURCES body_model_test.cc calibration_test.cc stereo_rig_test.cc projector_test.cc
  DEPS hmc_model opencv_imgproc)
# The dense reference renderer splats millions of surface points; optimise it even in Debug
# so the suite stays fast.
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/projector_test.cc
  PROPERTIES COMPILE_OPTIONS "-O2")
hmc_test(model_alloc_test SOURCES projector_alloc_test.cc DEPS hmc_model)
