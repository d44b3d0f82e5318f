hmc_library(hmc_cues_blobs3d
  SOURCES blobs3d/face_detector.cc blobs3d/blobs3d_cue.cc
  DEPS hmc_cues_skin hmc_cues_preprocess hmc_model opencv_imgproc opencv_objdetect
       opencv_calib3d)
target_link_libraries(hmc_cues INTERFACE hmc_cues_blobs3d)
