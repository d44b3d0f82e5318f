hmc_library(hmc_core
  SOURCES config.cc config_doc.cc data_dir.cc logging.cc files.cc
  DEPS yaml-cpp spdlog::spdlog fmt::fmt opencv_core Threads::Threads)
