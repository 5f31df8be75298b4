# Unit and synthetic-acceptance tests of the box vision pipeline.
# OpenCV is the reference of the camera-model test; the box's arm64 build
# (DOPPEL_BOX_ONLY) has no arm64 OpenCV and leaves that one test out.
if(DOPPEL_BOX_ONLY)
  find_package(OpenCV QUIET COMPONENTS core imgproc calib3d)
else()
  find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
endif()

doppel_add_gtest(firmware_blob_test
  SOURCES test_blob.cpp
  LIBS doppel::vision doppel::sim
  LABELS firmware)

if(OpenCV_FOUND)
doppel_add_gtest(firmware_camera_test
  SOURCES test_camera.cpp
  LIBS doppel::vision doppel::sim opencv_core opencv_calib3d
  LABELS firmware)
target_include_directories(firmware_camera_test PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()

doppel_add_gtest(firmware_atomic_file_test
  SOURCES test_atomic_file.cpp
  LIBS doppel::fileio
  LABELS firmware
  SANITIZED)

# Issue 15: centroids, cut and merged blobs on frames from an independent
# renderer (test_blob_hard.cpp), against a slow reference fit.
doppel_add_gtest(firmware_blob_hard_test
  SOURCES test_blob_hard.cpp
  LIBS doppel::vision doppel::sim
  LABELS firmware)

doppel_add_gtest(firmware_json_test
  SOURCES test_json.cpp
  LIBS doppel::vision
  LABELS firmware
  SANITIZED)

doppel_add_gtest(firmware_recon_test
  SOURCES test_recon.cpp
  LIBS doppel::vision doppel::sim
  LABELS firmware)

doppel_add_gtest(firmware_track_test
  SOURCES test_track.cpp
  LIBS doppel::vision doppel::sim
  LABELS firmware)

# The portable (non-SSE2) scan path that ARM boxes run, built here on x86.
doppel_add_gtest(firmware_blob_portable_test
  SOURCES test_blob.cpp ${PROJECT_SOURCE_DIR}/firmware/src/vision/blob.c
          ${PROJECT_SOURCE_DIR}/firmware/src/vision/blobfit.c
  LIBS doppel::sim
  LABELS firmware)
target_compile_definitions(firmware_blob_portable_test PRIVATE BLOB_PORTABLE)

find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON_T REQUIRED IMPORTED_TARGET libcjson)
find_package(PNG REQUIRED)
doppel_add_gtest(firmware_tools_test
  SOURCES test_tools.cpp
  LIBS PkgConfig::CJSON_T PNG::PNG
  LABELS firmware)
add_dependencies(firmware_tools_test doppel-blobs doppel-recon doppel-sim-booth)
target_compile_definitions(firmware_tools_test PRIVATE
  DOPPEL_BLOBS="$<TARGET_FILE:doppel-blobs>"
  DOPPEL_RECON="$<TARGET_FILE:doppel-recon>"
  DOPPEL_SIM_BOOTH="$<TARGET_FILE:doppel-sim-booth>")

# doppel-capd: the pure parts (table-driven C tests, also under ASan+UBSan).
foreach(t assembler config control recording)
  doppel_add_c_test(firmware_capd_${t}_test
    SOURCES test_capd_${t}.c
    LIBS doppel::capd
    LABELS firmware
    SANITIZED)
endforeach()
foreach(t assembler config control recording)
  target_compile_definitions(firmware_capd_${t}_test PRIVATE _GNU_SOURCE)
endforeach()

# doppel-capd end to end on loopback (the sim camera): streaming, the fault
# tests, record -> replay, the golden recording, bad input, the control
# channel. A few seconds each; SANITIZED, so the sanitizer build runs the
# ASan+UBSan daemon through the same faults (a leak fails its exit code).
add_executable(firmware_capd_daemon_test test_capd_daemon.c)
target_link_libraries(firmware_capd_daemon_test PRIVATE doppel::capd)
target_compile_definitions(firmware_capd_daemon_test PRIVATE _GNU_SOURCE)
doppel_warnings(firmware_capd_daemon_test)
add_dependencies(firmware_capd_daemon_test doppel-capd doppel-sim-booth doppel-capctl)
if(TARGET doppel_sanitized_tests)
  add_dependencies(doppel_sanitized_tests firmware_capd_daemon_test)
endif()
# doppel-calib capture against the daemon (only where calibration-rig is built).
if(TARGET doppel-calib)
  # The calibration tests' synthetic booth, rendered as a frame folder.
  add_executable(capd_board_views capd_board_views.cpp)
  target_link_libraries(capd_board_views PRIVATE calib_test_scene)
  target_include_directories(capd_board_views PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/calibration-rig)
  doppel_warnings(capd_board_views)
  add_test(NAME firmware_capd_calib-capture
    COMMAND firmware_capd_daemon_test $<TARGET_FILE:doppel-capd> calib-capture
            ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/capd $<TARGET_FILE:doppel-sim-booth>
            $<TARGET_FILE:doppel-capctl> $<TARGET_FILE:doppel-calib> $<TARGET_FILE:capd_board_views>
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(firmware_capd_calib-capture PROPERTIES LABELS firmware TIMEOUT 60 RUN_SERIAL ON
    SKIP_RETURN_CODE 77)
endif()
foreach(mode stream faults-stop faults-late client reload signals record-replay golden bad-input control bus images capctl multicast)
  add_test(NAME firmware_capd_${mode}
    COMMAND firmware_capd_daemon_test $<TARGET_FILE:doppel-capd> ${mode}
            ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/capd $<TARGET_FILE:doppel-sim-booth>
            $<TARGET_FILE:doppel-capctl>
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(firmware_capd_${mode} PROPERTIES LABELS "firmware;sanitized" TIMEOUT 60 RUN_SERIAL ON
    SKIP_RETURN_CODE 77)
  if(DOPPEL_SANITIZE OR DOPPEL_FUZZ)
    # The sanitized daemon is ~3x slower: the sim runs at 50 Hz there.
    set_tests_properties(firmware_capd_${mode} PROPERTIES ENVIRONMENT DOPPEL_CAPD_TEST_FPS=50)
  endif()
endforeach()
# Hardware protocol codecs (doppel::hw): booth bus + DBC, candump logs.
doppel_add_gtest(firmware_booth_bus_test
  SOURCES test_booth_bus.cpp
  LIBS doppel::hw
  LABELS firmware
  SANITIZED)
target_compile_definitions(firmware_booth_bus_test PRIVATE
  DOPPEL_BOOTH_DBC="${PROJECT_SOURCE_DIR}/firmware/doppel_booth.dbc")
doppel_add_gtest(firmware_candump_test
  SOURCES test_candump.cpp
  LIBS doppel::hw
  LABELS firmware
  SANITIZED)
doppel_add_gtest(firmware_flex3_proto_test
  SOURCES test_flex3_proto.cpp
  LIBS doppel::hw doppel::vision
  LABELS firmware
  SANITIZED)
doppel_add_gtest(firmware_sync_sched_test
  SOURCES test_sync_sched.cpp
  LIBS doppel::hw
  LABELS firmware)
doppel_add_gtest(firmware_bus_sim_test
  SOURCES test_bus_sim.cpp
  LIBS doppel::hal_bus_sim doppel::hw
  LABELS firmware
  SANITIZED)
doppel_add_c_test(firmware_notify_test
  SOURCES test_notify.c
  LIBS doppel::notify
  LABELS firmware)
if(TARGET doppel_hal_linux)
  # Needs AF_CAN and a vcan0 interface; skips (77) without them.
  doppel_add_c_test(firmware_bus_socketcan_test
    SOURCES test_bus_socketcan.c
    LIBS doppel::hal_linux doppel::hw
    LABELS firmware)
  # Configuration errors always; the master on a real chip only when
  # DOPPEL_GPIO_CHIP/DOPPEL_GPIO_SYNC_LINE name a free line (else 77).
  doppel_add_c_test(firmware_sync_gpiod_test
    SOURCES test_sync_gpiod.c
    LIBS doppel::hal_linux doppel::hw
    LABELS firmware)
  doppel_add_gtest(firmware_flex3_firmware_test
    SOURCES test_flex3_firmware.cpp
    LIBS doppel::hal_linux doppel::hw
    LABELS firmware)
  # Real cameras only; skips (77) without a 0x131d USB device.
  doppel_add_c_test(firmware_cam_flex3_test
    SOURCES test_cam_flex3.c
    LIBS doppel::hal_linux doppel::hw
    LABELS firmware)
endif()
# The .deb (cmake/DoppelPackaging.cmake); skips (77) without doppel-capd.
add_test(NAME firmware_deb_contents_test
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/deb_contents_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(firmware_deb_contents_test PROPERTIES
  SKIP_RETURN_CODE 77 LABELS firmware TIMEOUT 300)
doppel_add_c_test(firmware_performer_scripts_test
  SOURCES test_performer_scripts.c
  LIBS doppel::sim
  LABELS firmware
  SANITIZED)
