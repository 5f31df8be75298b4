# Host unit tests. Parser tests are SANITIZED (also run under ASan+UBSan).
doppel_add_gtest(host_model_test SOURCES model_test.cpp LIBS doppel::model SANITIZED LABELS host)
doppel_add_gtest(host_io_test SOURCES io_test.cpp LIBS doppel::io SANITIZED LABELS host)
doppel_add_gtest(host_solve_test SOURCES solve_test.cpp LIBS doppel::fake doppel::io doppel::solve LABELS host)
doppel_add_gtest(host_receiver_test SOURCES receiver_test.cpp LIBS doppel::io SANITIZED LABELS host)
doppel_add_gtest(host_accuracy_test SOURCES accuracy_test.cpp LIBS doppel::fake doppel::io doppel::solve LABELS host)
add_test(NAME host_cli_test
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE_DIR:doppel-fake>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(host_cli_test PROPERTIES TIMEOUT 120 LABELS host)
doppel_add_gtest(host_fake_test SOURCES fake_test.cpp LIBS doppel::fake doppel::io LABELS host)
doppel_add_gtest(host_body_shape_test SOURCES body_shape_test.cpp LIBS doppel::io LABELS host)
doppel_add_gtest(host_physics_collision_test SOURCES physics_collision_test.cpp LIBS doppel::physics SANITIZED LABELS host)
if(TARGET doppel_ragdoll)
  doppel_add_gtest(host_physics_ragdoll_test SOURCES physics_ragdoll_test.cpp
    LIBS doppel::ragdoll doppel::io LABELS host)
  target_compile_definitions(host_physics_ragdoll_test PRIVATE
    DOPPEL_GEN_REACTIONS="$<TARGET_FILE:doppel-gen-reactions>")
  add_dependencies(host_physics_ragdoll_test doppel-gen-reactions)
endif()
doppel_add_gtest(host_control_test SOURCES control_test.cpp LIBS doppel::control_files doppel::control doppel::fake LABELS host)
target_compile_definitions(host_control_test PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
doppel_add_gtest(host_walk_acceptance_test SOURCES walk_acceptance_test.cpp
  LIBS doppel::walk doppel::fake doppel::io doppel::solve LABELS host)
add_test(NAME host_doppel_host_cli_test
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/host_cli_test.sh $<TARGET_FILE_DIR:doppel-host>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(host_doppel_host_cli_test PROPERTIES TIMEOUT 120 LABELS host)
doppel_add_gtest(host_walk_test SOURCES walk_test.cpp LIBS doppel::walk doppel::fake doppel::io LABELS host)
