# Person detection from stereo depth alone (issue 26): no colour.
hmc_library(hmc_cues_person
  SOURCES person/person_detector.cc person/silhouette.cc
  DEPS hmc_cues_blobs3d hmc_model opencv_core opencv_imgproc)
target_link_libraries(hmc_cues INTERFACE hmc_cues_person)
