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
