# firmware/: the box vision pipeline (pure C11), its camera simulator, tools
# and benchmarks. Depends on common/ only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
find_package(PNG REQUIRED)

doppel_add_library(vision
  SOURCES src/vision/blob.c src/vision/camera.c src/vision/json.c src/vision/calib_json.c
          src/vision/recon.c src/vision/hungarian.c src/vision/track.c src/vision/pipeline.c
          src/vision/markerset.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
  LIBS doppel::common m
  PRIVATE_LIBS PkgConfig::CJSON)

doppel_add_library(sim
  SOURCES src/sim/sim.c src/sim/performer.c src/sim/sim_booth.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
  LIBS doppel::vision m)

# Command-line tools (I/O lives here, not in the libraries).
add_library(doppel_tools_common STATIC tools/image_io.c tools/cli.c tools/jsonl.c tools/out_file.c tools/frame_folder.c)
target_include_directories(doppel_tools_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(doppel_tools_common PUBLIC doppel::vision PNG::PNG m)
doppel_warnings(doppel_tools_common)

foreach(tool blobs recon sim-booth)
  string(REPLACE "-" "_" src ${tool})
  add_executable(doppel-${tool} tools/doppel_${src}.c)
  target_link_libraries(doppel-${tool} PRIVATE doppel_tools_common doppel::sim)
  # Default data (marker sets) when the tool is run outside the source tree.
  target_compile_definitions(doppel-${tool} PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  doppel_warnings(doppel-${tool})
endforeach()

# Benchmarks (scripts/bench). OpenCV is only the comparison baseline.
if(DOPPEL_BENCH)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc)
  doppel_add_benchmark(bench_vision
    SOURCES bench/bench_vision.cpp
    LIBS doppel::vision doppel::sim opencv_core opencv_imgproc)
  if(TARGET bench_vision)
    target_include_directories(bench_vision PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_compile_definitions(bench_vision PRIVATE DOPPEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endif()

# libFuzzer targets for what comes from outside: calibration and marker-set
# files, and stripe records from cameras (clang + DOPPEL_FUZZ only).
foreach(f calib markerset stripes)
  doppel_add_fuzzer(firmware_${f}
    SOURCES fuzz/fuzz_${f}.c
    LIBS doppel::vision
    CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/fuzz/${f})
endforeach()
