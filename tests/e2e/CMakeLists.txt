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
