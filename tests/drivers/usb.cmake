# Usb3VisionMonitor under umockdev (libumockdev + libumockdev-preload, Debian umockdev and
# libumockdev-dev). The test re-runs each case under LD_PRELOAD itself.
pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
hmc_test(drivers_usb_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/usb_test.cc ${CMAKE_CURRENT_LIST_DIR}/usb_serial_ports_test.cc
  DEPS hmc_drivers_usb PkgConfig::UMOCKDEV
  TIMEOUT 60)

# hmc-devices end to end. USB: under umockdev-run with the described host (no control pipe is
# emulated there, so the camera is listed with "serial unknown" and the reason). GigE: Aravis'
# own fake camera on 127.0.0.1 in a private network namespace, so discovery broadcasts never
# leave the test; discovery is retried a few times in case the camera is not bound yet.
# Both check the exit status as well as the output (tests/common/expect_output.sh).
set(hmc_expect_output ${CMAKE_SOURCE_DIR}/tests/common/expect_output.sh)
add_test(NAME hmc_devices_lists_usb3_vision_under_umockdev
  COMMAND ${hmc_expect_output} "2676:ba02 .*serial unknown.* on bus 2 port 2-1 \\(5000 Mbit/s\\)"
          umockdev-run
          --device ${CMAKE_CURRENT_LIST_DIR}/data/usb/host_with_usb3_vision_camera.umockdev
          -- $<TARGET_FILE:hmc-devices> --no-gige --no-serial)
set_tests_properties(hmc_devices_lists_usb3_vision_under_umockdev PROPERTIES TIMEOUT 30)
add_test(NAME hmc_devices_finds_fake_gige_camera_in_netns
  COMMAND unshare -n sh -c "ip link set lo up && (arv-fake-gv-camera-0.8 -i 127.0.0.1 >/dev/null 2>&1 & echo $! > fake.pid) && for attempt in 1 2 3 4 5; do ${hmc_expect_output} 'Aravis-Fake-GV01.*address 127.0.0.1' $<TARGET_FILE:hmc-devices> --no-usb --no-serial && break; done; status=$?; kill $(cat fake.pid); exit $status"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(hmc_devices_finds_fake_gige_camera_in_netns PROPERTIES TIMEOUT 30)
