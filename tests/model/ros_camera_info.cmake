# ROS camera_info files to and from rig.yaml (src/model/ros_camera_info.h).
hmc_test(model_ros_camera_info_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/ros_camera_info_test.cc
  DEPS hmc_model
  TIMEOUT 30)
