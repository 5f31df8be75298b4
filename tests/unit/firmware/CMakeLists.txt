# Unit and synthetic-acceptance tests of the box vision pipeline.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)

doppel_add_gtest(firmware_blob_test
  SOURCES test_blob.cpp
  LIBS doppel::vision doppel::sim
  LABELS firmware)

doppel_add_gtest(firmware_camera_test
  SOURCES test_camera.cpp
  LIBS doppel::vision doppel::sim opencv_core opencv_calib3d
  LABELS firmware)
target_include_directories(firmware_camera_test PRIVATE ${OpenCV_INCLUDE_DIRS})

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
add_dependencies(firmware_capd_daemon_test doppel-capd)
if(TARGET doppel_sanitized_tests)
  add_dependencies(doppel_sanitized_tests firmware_capd_daemon_test)
endif()
foreach(mode stream faults-stop faults-late client reload signals record-replay golden bad-input control)
  add_test(NAME firmware_capd_${mode}
    COMMAND firmware_capd_daemon_test $<TARGET_FILE:doppel-capd> ${mode}
            ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/capd
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(firmware_capd_${mode} PROPERTIES LABELS "firmware;sanitized" TIMEOUT 60 RUN_SERIAL ON)
endforeach()
