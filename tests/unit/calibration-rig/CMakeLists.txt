# Tests for calibration-rig/ (doppel::calib). Generated image fixtures are
# cached under the build tree, never committed.
set(CALIB_FIXTURE_DIR ${PROJECT_BINARY_DIR}/test-fixtures/calibration-rig)
add_library(calib_test_scene STATIC booth_scene.cpp)
target_link_libraries(calib_test_scene PUBLIC doppel::calib)
target_compile_definitions(calib_test_scene PUBLIC DOPPEL_CALIB_FIXTURE_DIR="${CALIB_FIXTURE_DIR}")
doppel_warnings(calib_test_scene)

doppel_add_gtest(calib_detect_test
  SOURCES test_detect.cpp
  LIBS doppel::calib
  LABELS calib)
doppel_add_gtest(calib_solve_test
  SOURCES test_solve.cpp
  LIBS calib_test_scene
  LABELS calib)
doppel_add_gtest(calib_board_test
  SOURCES test_board.cpp
  LIBS doppel::calib
  LABELS calib)
doppel_add_gtest(calib_bad_input_test
  SOURCES test_bad_input.cpp
  LIBS calib_test_scene
  LABELS calib)
doppel_add_gtest(calib_cli_test
  SOURCES test_cli.cpp
  LIBS calib_test_scene
  LABELS calib)
target_compile_definitions(calib_cli_test PRIVATE DOPPEL_CALIB_EXE="$<TARGET_FILE:doppel-calib>")
add_dependencies(calib_cli_test doppel-calib)
doppel_add_benchmark(calib_bench
  SOURCES bench_calib.cpp
  LIBS calib_test_scene)
doppel_add_fuzzer(calib_json
  SOURCES fuzz_calib_json.cpp
  LIBS doppel::calib
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/calibration-rig/fuzz-corpus)
doppel_add_fuzzer(calib_image
  SOURCES fuzz_calib_image.cpp
  LIBS doppel::calib doppel::common
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/fuzz/image)
