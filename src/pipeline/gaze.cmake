# Gaze controller: keeps the tracked head near the image centre by commanding the pan-tilt unit.
# A plain class; the tracker's flow graph wires it to the estimate and to a PanTilt.
hmc_library(hmc_pipeline_gaze
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/gaze/gaze_controller.cc
  DEPS hmc_core hmc_drivers_ptu Eigen3::Eigen)
target_link_libraries(hmc_pipeline INTERFACE hmc_pipeline_gaze)
