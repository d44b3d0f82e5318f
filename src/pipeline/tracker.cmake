# The tracker: its config, the TBB flow graph wiring the cue, filter and output stages, and the
# output writers (poses.jsonl, UDP publisher, overlay, live view).
hmc_library(hmc_pipeline_tracker
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/tracker/tracker_config.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/cue_stages.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/pose_output.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/overlay_writer.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/tracking_proposals.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/skin_adaptation_loop.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/track_monitor.cc
          ${CMAKE_CURRENT_LIST_DIR}/tracker/tracker.cc
  DEPS hmc_pipeline_runtime hmc_pipeline_gaze hmc_pipeline_live_view hmc_drivers_ptu
       hmc_cues_combined hmc_cues_person hmc_pf_core hmc_drivers_recording hmc_core hmc_model
       TBB::tbb spdlog::spdlog fmt::fmt opencv_core opencv_imgproc opencv_imgcodecs
       opencv_videoio)
target_link_libraries(hmc_pipeline INTERFACE hmc_pipeline_tracker)
