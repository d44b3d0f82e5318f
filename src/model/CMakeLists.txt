hmc_library(hmc_model
  SOURCES state.cc body_model.cc calibration.cc ros_camera_info.cc stereo_rig.cc projector.cc
          arm_reach.cc joint_fit.cc
  DEPS hmc_core Eigen3::Eigen opencv_core opencv_calib3d)
