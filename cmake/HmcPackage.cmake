# Install rules and the Debian package (issue 30):
#   cmake --build --preset release --target package   ->   build/release/hmc_<version>_amd64.deb
# Under the prefix: the tools in bin/ (hmc_tool installs each), the shared data in
# share/hmc/config (the tools find it relative to themselves, core/data_dir.h), plot-benchmark.py
# and plot-study.py in share/hmc/tools, the docs in share/doc/hmc. Outside it, at absolute paths
# (stage them with DESTDIR): the default config /etc/hmc/tracker.yaml (a conffile), the systemd
# unit and the udev rule. deploy/debian/ holds the maintainer scripts: the user hmc, purge.
include(GNUInstallDirs)

set(HMC_INSTALL_SYSCONFDIR "/etc/hmc" CACHE PATH "Where the default tracker.yaml is installed")
set(HMC_INSTALL_SYSTEMD_UNITDIR "/lib/systemd/system" CACHE PATH "Where the systemd unit goes")
set(HMC_INSTALL_UDEV_RULESDIR "/lib/udev/rules.d" CACHE PATH "Where the udev rule goes")

install(DIRECTORY ${CMAKE_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/hmc/config)
install(PROGRAMS ${CMAKE_SOURCE_DIR}/tools/plot-benchmark.py
                 ${CMAKE_SOURCE_DIR}/tools/plot-study.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/hmc/tools)
install(FILES ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/docs/robot-setup.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${CMAKE_SOURCE_DIR}/config/default.yaml DESTINATION ${HMC_INSTALL_SYSCONFDIR}
        RENAME tracker.yaml)
install(FILES ${CMAKE_SOURCE_DIR}/deploy/hmc-track.service
        DESTINATION ${HMC_INSTALL_SYSTEMD_UNITDIR})
install(FILES ${CMAKE_SOURCE_DIR}/deploy/60-hmc.rules DESTINATION ${HMC_INSTALL_UDEV_RULESDIR})

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME hmc)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "hmc maintainers <maintainers@users.noreply.hmc.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "headless 3D upper-body motion capture for a robot's stereo head")
set(CPACK_PACKAGE_DESCRIPTION
    "hmc-track estimates a person's 14-DOF upper-body pose from a short-baseline stereo head on
a pan-tilt unit, live from GigE Vision / USB3 Vision cameras (Aravis) or from recordings,
with partitioned and quasi-Monte-Carlo particle filters. The package holds the tracker and
its tools, the shared data in /usr/share/hmc, the default config /etc/hmc/tracker.yaml, the
systemd unit hmc-track.service (not enabled), a udev rule for the cameras and the PTU's
serial adapter, and the system user hmc.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # hmc_<version>_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# The shared libraries the binaries link, from dpkg-shlibdeps (dpkg-dev), plus the maintainer
# scripts' adduser. The rest is optional: opencv-doc's photographs (hmc-synth's cluttered
# room), opencv-data's face cascade (3d.use_face_detector), matplotlib (hmc-eval --plot).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "opencv-doc, opencv-data, python3-matplotlib, aravis-tools")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${CMAKE_SOURCE_DIR}/deploy/debian/conffiles;${CMAKE_SOURCE_DIR}/deploy/debian/postinst;${CMAKE_SOURCE_DIR}/deploy/debian/prerm;${CMAKE_SOURCE_DIR}/deploy/debian/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)
