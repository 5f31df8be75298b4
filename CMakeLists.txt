cmake_minimum_required(VERSION 3.20)
project(doppel VERSION 0.1.0 DESCRIPTION "Motion-capture booth for third-person-view games"
        LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(DOPPEL_WERROR "Treat warnings as errors (on in CI)" OFF)
option(DOPPEL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DOPPEL_HW_BACKENDS "Build the real hardware backends (libusb, libgpiod, SocketCAN)" ON)
option(DOPPEL_BENCH "Build the Google Benchmark programs (scripts/bench)" ON)
option(DOPPEL_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(DOPPEL_BOX_ONLY "Only common/ and firmware/ with their tests (the box's arm64 build)" OFF)
set(DOPPEL_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")

if(DOPPEL_FUZZ AND NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DOPPEL_FUZZ=ON needs clang (CMAKE_C_COMPILER=clang, CMAKE_CXX_COMPILER=clang++)")
endif()
if(DOPPEL_SANITIZE OR DOPPEL_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DOPPEL_FUZZ)
  # Coverage instrumentation for everything, not only the fuzz targets'
  # own files: without it libFuzzer is blind inside the parsers it drives
  # (it saw 74 counters of fuzz_marker_jsonl's own file and none of the
  # JSONL reader's).
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(Doppel)
include(GoogleTest)
find_package(GTest REQUIRED)
if(DOPPEL_BENCH)
  find_package(benchmark REQUIRED)
endif()
find_package(PkgConfig REQUIRED)

enable_testing()
add_custom_target(doppel_benchmarks)
add_custom_target(doppel_fuzzers)
add_custom_target(doppel_sanitized_tests)

# Module order follows the dependencies: common/ depends on nothing;
# firmware/, host/ and calibration-rig/ depend on common/ only.
add_subdirectory(common)
set(DOPPEL_MODULES firmware host calibration-rig)
if(DOPPEL_BOX_ONLY)
  set(DOPPEL_MODULES firmware)
endif()
foreach(module ${DOPPEL_MODULES})
  if(EXISTS ${PROJECT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(tests)

# The box package (.deb): needs the doppel-capd target (cmake/DoppelPackaging.cmake).
include(DoppelPackaging)
