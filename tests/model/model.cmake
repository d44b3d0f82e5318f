hmc_test(model_test
  SOURCES body_model_test.cc calibration_test.cc stereo_rig_test.cc projector_test.cc
          arm_reach_test.cc joint_fit_test.cc
  DEPS hmc_model opencv_imgproc)
# The dense reference renderer splats millions of surface points; optimise it even in Debug
# so the suite stays fast.
set_source_files_properties(${CMAKE_CURRENT_LIST_DIR}/projector_test.cc
  PROPERTIES COMPILE_OPTIONS "-O2")
hmc_test(model_alloc_test SOURCES projector_alloc_test.cc DEPS hmc_model)

# The projector's portable path (what targets without SSE2 compile) against the same reference
# tests: the model library built again with HMC_PROJECTOR_SCALAR.
get_target_property(hmc_model_sources hmc_model SOURCES)
list(TRANSFORM hmc_model_sources PREPEND ${CMAKE_SOURCE_DIR}/src/model/)
add_library(hmc_model_scalar STATIC ${hmc_model_sources})
target_include_directories(hmc_model_scalar PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(hmc_model_scalar PUBLIC hmc_core Eigen3::Eigen opencv_core opencv_calib3d
                      PRIVATE hmc_warnings)
target_compile_definitions(hmc_model_scalar PRIVATE HMC_PROJECTOR_SCALAR)
hmc_test(model_scalar_projector_test SOURCES projector_test.cc DEPS hmc_model_scalar opencv_imgproc)
