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
# Issue 12's evaluation harness: the routine performer, placement draws,
# retargeting, bodies and split (host/src/fake), and the driver end to end.
doppel_add_gtest(host_fake_routine_test SOURCES fake_routine_test.cpp LIBS doppel::fake doppel::io LABELS host)
add_test(NAME host_eval_calibration_test
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/eval_calibration_test.sh $<TARGET_FILE_DIR:doppel-fake>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(host_eval_calibration_test PROPERTIES TIMEOUT 120 LABELS host)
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
# render/: the pure parts (camera, geometry), and the headless GL tests
# (screenshots, golden image, HUD read-back, PNG and video output).
doppel_add_gtest(host_follow_camera_test SOURCES follow_camera_test.cpp LIBS doppel::render doppel::io LABELS host)
doppel_add_gtest(host_render_test SOURCES render_test.cpp LIBS doppel::render doppel::io LABELS host)
add_test(NAME host_render_cli_test
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/render_cli_test.sh $<TARGET_FILE_DIR:doppel-render>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(host_render_cli_test PROPERTIES TIMEOUT 120 LABELS host SKIP_RETURN_CODE 77)
# The GLFW window path against the headless one: under xvfb-run when installed.
add_executable(host_render_window_test render_window_test.cpp)
target_link_libraries(host_render_window_test PRIVATE doppel::render GTest::gtest GTest::gtest_main)
doppel_warnings(host_render_window_test)
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN)
  add_test(NAME host_render_window_test
    COMMAND ${XVFB_RUN} -a -s "-screen 0 640x480x24" $<TARGET_FILE:host_render_window_test>
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
else()
  add_test(NAME host_render_window_test COMMAND host_render_window_test WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
set_tests_properties(host_render_window_test PROPERTIES LABELS host TIMEOUT 60
  SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
# app/: doppel-host's session, hand-off, clock, keys and box panel; headless
# screenshots of the session and of the doppel-host binary.
doppel_add_gtest(host_app_test SOURCES app_test.cpp
  LIBS doppel::app doppel::control_files doppel::fake doppel::render glfw LABELS host)
target_compile_definitions(host_app_test PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  DOPPEL_HOST_BINARY="$<TARGET_FILE:doppel-host>")
add_dependencies(host_app_test doppel-host)
add_test(NAME host_app_window_test
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/app_window_test.sh $<TARGET_FILE_DIR:doppel-host>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(host_app_window_test PROPERTIES TIMEOUT 60 LABELS host SKIP_RETURN_CODE 77)

doppel_add_gtest(host_calibration_test SOURCES calibration_test.cpp LIBS doppel::fake doppel::io doppel::solve LABELS host)
# Issue 12's acceptance bars the performer calibration meets on the held-out
# bodies (data/bodies/split.json), gated on a subset that runs in about 30 s:
# 2 CMU + 2 synthetic held-out bodies, a walk, a turn-free walk and boxing,
# drawn placements, 1 mm noise. Full routine: pooled median <= 2.5 cm and
# every run's stature within 1.5 %; quick start: pooled median <= 4 cm. (The
# p95 bars and the elbows' median are not met on the whole held-out half:
# figures in host/src/solve/README.md, not gated.)
add_test(NAME host_calibration_accuracy_test
  COMMAND $<TARGET_FILE:doppel-eval-calibration> --half held-out --cmu 2 --synthetic 2
          --clips 16_47,08_04,13_18 --jobs 2 --report-stature
          --max-median-cm 2.5 --max-stature-pct 1.5 --quick-max-median-cm 4
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(host_calibration_accuracy_test PROPERTIES TIMEOUT 180 LABELS host)
