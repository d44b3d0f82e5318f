# The tracker: its config, the TBB flow graph wiring the cue, filter and output stages, and the
# output writers (poses.jsonl, UDP publisher, overlay, live view).

# The config's doc table (config_docs.h), written from the config structs' `///` lines by a
# standard-library Python script whenever a header changes.
file(GLOB_RECURSE hmc_config_headers CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.h)
set(hmc_tracker_config_docs ${CMAKE_CURRENT_BINARY_DIR}/tracker_config_docs.cc)
add_custom_command(
  OUTPUT ${hmc_tracker_config_docs}
  COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/gen-config-docs.py
          --src ${CMAKE_SOURCE_DIR}/src --root hmc::pipeline::TrackerConfig
          --include pipeline/tracker/tracker_config.h
          --function hmc::pipeline::tracker_config_docs --out ${hmc_tracker_config_docs}
  DEPENDS ${CMAKE_SOURCE_DIR}/tools/gen-config-docs.py ${hmc_config_headers}
  COMMENT "Generating the tracker config's doc table from the config structs' /// lines"
  VERBATIM)

hmc_library(hmc_pipeline_tracker
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/tracker/tracker_config.cc
          ${hmc_tracker_config_docs}
          ${CMAKE_CURRENT_LIST_DIR}/tracker/cue_stages.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/pose_output.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/overlay_writer.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/tracking_proposals.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/proposal_stage.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/appearance_stage.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/skin_adaptation_loop.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/track_monitor.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/pose_refiner.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/tracker.cc
  DEPS hmc_pipeline_runtime hmc_pipeline_gaze hmc_pipeline_live_view hmc_drivers_ptu
       hmc_cues_combined hmc_cues_person hmc_pf_core hmc_drivers_recording hmc_core hmc_model
       TBB::tbb spdlog::spdlog fmt::fmt opencv_core opencv_imgproc opencv_imgcodecs
       opencv_videoio)
target_link_libraries(hmc_pipeline INTERFACE hmc_pipeline_tracker)
