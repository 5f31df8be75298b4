# Shared CMake helpers for every Doppel module.
include_guard(GLOBAL)

set(DOPPEL_WARNINGS -Wall -Wextra -Wpedantic)
if(DOPPEL_WERROR)
  list(APPEND DOPPEL_WARNINGS -Werror)
endif()

# doppel_warnings(target): the house warning set on one target.
function(doppel_warnings target)
  target_compile_options(${target} PRIVATE ${DOPPEL_WARNINGS})
endfunction()

# doppel_add_library(name SOURCES ... [PUBLIC_INCLUDE dir] [LIBS ...])
# Builds static library doppel_<name> with alias doppel::<name>.
function(doppel_add_library name)
  cmake_parse_arguments(A "" "" "SOURCES;PUBLIC_INCLUDE;LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(doppel_${name} STATIC ${A_SOURCES})
  add_library(doppel::${name} ALIAS doppel_${name})
  target_include_directories(doppel_${name} PUBLIC ${A_PUBLIC_INCLUDE})
  target_link_libraries(doppel_${name} PUBLIC ${A_LIBS} PRIVATE ${A_PRIVATE_LIBS})
  set_target_properties(doppel_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  doppel_warnings(doppel_${name})
endfunction()

# SANITIZED (for both test kinds below): also build and run this test in the
# clang ASan+UBSan build that scripts/test makes for the fuzzers (label
# "sanitized"). Use it for fast tests of code that parses untrusted input.
macro(doppel_mark_sanitized name)
  if(A_SANITIZED)
    list(APPEND A_LABELS sanitized)
    add_dependencies(doppel_sanitized_tests ${name})
  endif()
endmacro()

# doppel_add_c_test(name SOURCES ... LIBS ... [LABELS ...] [ARGS ...] [SANITIZED])
# A plain executable test: exit 0 = pass, 77 = skipped, anything else = fail.
function(doppel_add_c_test name)
  cmake_parse_arguments(A "SANITIZED" "WORKING_DIRECTORY" "SOURCES;LIBS;LABELS;ARGS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LIBS})
  doppel_warnings(${name})
  if(NOT A_WORKING_DIRECTORY)
    set(A_WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
  doppel_mark_sanitized(${name})
  add_test(NAME ${name} COMMAND ${name} ${A_ARGS} WORKING_DIRECTORY ${A_WORKING_DIRECTORY})
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 LABELS "${A_LABELS}")
  set_property(GLOBAL APPEND PROPERTY DOPPEL_TEST_TARGETS ${name})
endfunction()

# doppel_add_gtest(name SOURCES ... LIBS ... [LABELS ...] [SANITIZED])
# A GoogleTest executable; each TEST becomes one ctest test. GTEST_SKIP()
# shows as skipped in ctest.
function(doppel_add_gtest name)
  cmake_parse_arguments(A "SANITIZED" "WORKING_DIRECTORY" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LIBS} GTest::gtest GTest::gtest_main)
  doppel_warnings(${name})
  if(NOT A_WORKING_DIRECTORY)
    set(A_WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
  doppel_mark_sanitized(${name})
  # gtest_discover_tests cannot carry a list-valued property, so a gtest's
  # labels are joined into one ("host-sanitized"); ctest -L takes a regex, so
  # both -L host and -L sanitized still select it.
  string(REPLACE ";" "-" labels "${A_LABELS}")
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${A_WORKING_DIRECTORY}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${labels}" SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  set_property(GLOBAL APPEND PROPERTY DOPPEL_TEST_TARGETS ${name})
endfunction()

# doppel_add_benchmark(name SOURCES ... LIBS ...)
# A Google Benchmark executable, written to <build>/bench/ and run by scripts/bench.
function(doppel_add_benchmark name)
  if(NOT DOPPEL_BENCH)
    return()
  endif()
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LIBS} benchmark::benchmark)
  doppel_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  add_dependencies(doppel_benchmarks ${name})
endfunction()

# doppel_add_fuzzer(name SOURCES ... LIBS ... CORPUS dir)
# A libFuzzer target (clang + DOPPEL_FUZZ only). Registered as ctest test
# <name> with label "fuzz", running for DOPPEL_FUZZ_SECONDS from the
# committed seed corpus; a crash, leak or sanitizer report fails it.
function(doppel_add_fuzzer name)
  if(NOT DOPPEL_FUZZ)
    return()
  endif()
  cmake_parse_arguments(A "" "CORPUS" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_LIBS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  doppel_warnings(${name})
  add_dependencies(doppel_fuzzers ${name})
  set(work ${PROJECT_BINARY_DIR}/fuzz/${name})
  file(MAKE_DIRECTORY ${work}/corpus ${work}/artifacts)
  add_test(NAME ${name}
    COMMAND ${name} -max_total_time=${DOPPEL_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
            -print_final_stats=1 -artifact_prefix=${work}/artifacts/
            ${work}/corpus ${A_CORPUS})
  math(EXPR timeout "${DOPPEL_FUZZ_SECONDS} + 120")
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT ${timeout})
endfunction()
