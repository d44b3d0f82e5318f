# Pan-tilt unit: the PanTilt interface, the FLIR PTU-D46/E46 serial driver, and the PTU as part
# of a live rig (the `ptu:` driver keys of rig.yaml, frames stamped with pan/tilt).
hmc_library(hmc_drivers_ptu
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/ptu/flir_ptu.cc
          ${CMAKE_CURRENT_LIST_DIR}/ptu/position_history.cc
          ${CMAKE_CURRENT_LIST_DIR}/ptu/ptu_protocol.cc
          ${CMAKE_CURRENT_LIST_DIR}/ptu/ptu_rig.cc
          ${CMAKE_CURRENT_LIST_DIR}/ptu/serial_port.cc
  DEPS hmc_core hmc_model yaml-cpp fmt::fmt spdlog::spdlog Threads::Threads)
target_link_libraries(hmc_drivers INTERFACE hmc_drivers_ptu)
