# The box package (doppel-box .deb, CPack): doppel-capd and the box tools,
# the systemd unit, the udev rules, a default configuration generated from
# the daemon's own key table, the marker set and the installer's guide.
# Included at the end of the top-level CMakeLists.txt; does nothing when
# this build has no doppel-capd target.
include_guard(GLOBAL)

if(NOT TARGET doppel-capd)
  return()
endif()

# `cpack` installs without first building everything (the package test
# runs cpack after the targets it packs are built).
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)

set(pkg ${PROJECT_SOURCE_DIR}/firmware/packaging)
set(DOPPEL_BOX_DATA /usr/share/doppel)

# Default configuration: `doppel-capd --print-config` (the key table's
# defaults and documentation) with the box's choices applied.
set(box_conf ${PROJECT_BINARY_DIR}/packaging/capd.conf)
add_custom_command(OUTPUT ${box_conf}
  COMMAND ${CMAKE_COMMAND} -DCAPD=$<TARGET_FILE:doppel-capd>
          "-DEMULATOR=${CMAKE_CROSSCOMPILING_EMULATOR}"
          -DOUT=${box_conf} -DDATA=${DOPPEL_BOX_DATA}
          -P ${PROJECT_SOURCE_DIR}/cmake/gen_box_config.cmake
  DEPENDS doppel-capd ${PROJECT_SOURCE_DIR}/cmake/gen_box_config.cmake
  COMMENT "Generating the box's capd.conf")
add_custom_target(doppel_box_config ALL DEPENDS ${box_conf})

install(TARGETS doppel-capd doppel-blobs doppel-recon RUNTIME DESTINATION bin COMPONENT box)
install(FILES ${pkg}/doppel-capd.service DESTINATION /lib/systemd/system COMPONENT box)
install(FILES ${pkg}/60-doppel.rules DESTINATION /lib/udev/rules.d COMPONENT box)
install(FILES ${box_conf} DESTINATION /etc/doppel COMPONENT box)
install(FILES ${PROJECT_SOURCE_DIR}/data/markersets/booth13.json
  DESTINATION share/doppel/markersets COMPONENT box)
install(FILES ${PROJECT_SOURCE_DIR}/docs/BOOTH.md ${PROJECT_SOURCE_DIR}/firmware/doppel_booth.dbc
  DESTINATION share/doc/doppel-box COMPONENT box)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME doppel-box)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "Doppel maintainers <maintainers@doppel.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Doppel capture box: doppel-capd daemon, systemd unit, udev rules")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, systemd, udev")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${pkg}/postinst ${pkg}/prerm ${pkg}/postrm ${pkg}/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
  # dpkg-shlibdeps finds the arm64 libraries through the multiarch paths.
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS /usr/lib/aarch64-linux-gnu /lib/aarch64-linux-gnu)
endif()
include(CPack)
