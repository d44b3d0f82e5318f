# The Debian package and the installed layout (issue 30): no network, no chroot, a few seconds
# each. They read the built tools, which ctest finds built (tools/check-deb.sh does the chroot).
add_test(NAME deploy_deb_package_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_package_test.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_SOURCE_DIR} ${PROJECT_VERSION})
set_tests_properties(deploy_deb_package_test PROPERTIES TIMEOUT 180 LABELS deploy)
add_test(NAME deploy_installed_layout_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/installed_layout_test.sh ${CMAKE_BINARY_DIR}
                 ${CMAKE_SOURCE_DIR})
set_tests_properties(deploy_installed_layout_test PROPERTIES TIMEOUT 120 LABELS deploy)
