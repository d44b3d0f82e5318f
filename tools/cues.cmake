hmc_tool(hmc-learn-skin
  SOURCES hmc-learn-skin.cc
  DEPS hmc_cues_skin opencv_imgcodecs CLI11::CLI11)
