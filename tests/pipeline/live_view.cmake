# The --http live view: the server on an ephemeral loopback port (fast), and a real browser
# (headless Chromium) on the page of a real hmc-track run.
hmc_test(pipeline_live_view_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/live_view_test.cc
  DEPS hmc_pipeline_live_view PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json opencv_imgproc
       opencv_imgcodecs
  TIMEOUT 60)
hmc_test(pipeline_live_view_browser_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/live_view_browser_test.cc
  DEPS PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json opencv_core opencv_imgproc
       opencv_imgcodecs
  TIMEOUT 120)
add_dependencies(pipeline_live_view_browser_test hmc-track)
if(TARGET hmc-synth)
  add_dependencies(pipeline_live_view_browser_test hmc-synth)
endif()
