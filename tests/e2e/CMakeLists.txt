# End-to-end checks across tools.
add_test(NAME e2e_blender_import
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/blender_import.sh $<TARGET_FILE_DIR:doppel-solve>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e_blender_import PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 LABELS e2e)
