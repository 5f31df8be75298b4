# End-to-end checks across tools.
add_test(NAME e2e_blender_import
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/blender_import.sh $<TARGET_FILE_DIR:doppel-solve>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_blender_import PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 LABELS e2e)
add_test(NAME e2e_demo
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh ${CMAKE_BINARY_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_demo PROPERTIES TIMEOUT 120 LABELS e2e)
add_test(NAME e2e_bad_input_sweep
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_sweep.sh ${CMAKE_BINARY_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_bad_input_sweep PROPERTIES TIMEOUT 300 LABELS e2e)
# The same sweep in the clang ASan+UBSan build of scripts/test (label
# "sanitized"): a sanitizer report fails a case. ASan's shadow memory
# inflates max RSS, so that run allows 2 GB; the 512 MB bound is the gcc run's.
if(DOPPEL_FUZZ)
  add_test(NAME e2e_bad_input_sweep_sanitized
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_sweep.sh ${CMAKE_BINARY_DIR} 2048
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(e2e_bad_input_sweep_sanitized PROPERTIES TIMEOUT 600 LABELS sanitized
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  add_dependencies(doppel_sanitized_tests doppel-solve doppel-fake doppel-eval doppel-body-shape
    doppel-recon doppel-blobs doppel-sim-booth doppel-calib)
endif()
# Fault tests (issue 14): doppel-capd (sim) -> doppel-solve --listen on
# loopback, with loss/duplication/reordering (doppel-lossy-proxy), SIGKILL
# restarts, a camera out, full and read-only disks, a control-channel flood.
add_executable(doppel-lossy-proxy lossy_proxy.c)
target_link_libraries(doppel-lossy-proxy PRIVATE doppel::common)
doppel_warnings(doppel-lossy-proxy)
add_executable(e2e_fault_test fault_test.c)
target_link_libraries(e2e_fault_test PRIVATE doppel::capd m)
doppel_warnings(e2e_fault_test)
add_dependencies(e2e_fault_test doppel-capd doppel-solve doppel-lossy-proxy)
foreach(mode lossy restart camera disk flood)
  add_test(NAME e2e_fault_${mode}
    COMMAND e2e_fault_test ${mode} $<TARGET_FILE:doppel-capd> $<TARGET_FILE:doppel-solve>
            $<TARGET_FILE:doppel-lossy-proxy>
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(e2e_fault_${mode} PROPERTIES LABELS "e2e;fault" TIMEOUT 60 RUN_SERIAL ON
    SKIP_RETURN_CODE 77)
  if(DOPPEL_SANITIZE OR DOPPEL_FUZZ)
    # The sanitized daemon is ~3x slower: the sim runs at 50 Hz there.
    set_tests_properties(e2e_fault_${mode} PROPERTIES ENVIRONMENT DOPPEL_CAPD_TEST_FPS=50)
  endif()
endforeach()
# The latency budget by stage, box frame -> solved posture on loopback
# (scripts/bench BM_E2eLatency; docs/PERFORMANCE.md).
doppel_add_benchmark(bench_e2e_latency
  SOURCES bench_e2e_latency.cpp
  LIBS doppel::capd doppel::io doppel::solve)
if(TARGET bench_e2e_latency)
  target_compile_definitions(bench_e2e_latency PRIVATE DOPPEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
