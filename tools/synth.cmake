# hmc-synth: synthetic stereo recordings with ground truth (sim world + renderer + Recorder).
hmc_tool(hmc-synth
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/hmc-synth.cc
  DEPS hmc_sim_synth hmc_drivers_recording CLI11::CLI11 fmt::fmt opencv_imgcodecs
       opencv_calib3d)
