# host/: the C++17 host side. One static library per folder under src/, the
# executables under apps/. Depends on common/ only.
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

set(HOST_SRC ${CMAKE_CURRENT_SOURCE_DIR}/src)

doppel_add_library(model
  SOURCES src/model/rotvec.cpp src/model/human_model.cpp src/model/anthropometry.cpp
          src/model/body_shape.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS glm::glm)

doppel_add_library(solve
  SOURCES src/solve/marker_set.cpp src/solve/rigid_fit.cpp src/solve/two_bone_ik.cpp
          src/solve/pose_solver.cpp src/solve/performer_calibration.cpp
          src/solve/evaluation.cpp src/solve/sequence.cpp src/solve/shoulder_fit.cpp
          src/solve/score.cpp src/solve/routine_segmenter.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::model)

doppel_add_library(io
  SOURCES src/io/input_error.cpp src/io/json_util.cpp src/io/bvh.cpp src/io/joint_map.cpp src/io/marker_set_file.cpp
          src/io/marker_jsonl.cpp src/io/posture_jsonl.cpp src/io/receiver.cpp src/io/udp_sender.cpp
          src/io/body_shapes.cpp src/io/output_file.cpp src/io/calibration_report_file.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::solve doppel::model doppel::common nlohmann_json::nlohmann_json)

doppel_add_library(physics
  SOURCES src/physics/collision.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::model)

doppel_add_library(fake
  SOURCES src/fake/marker_synth.cpp src/fake/scripted_performer.cpp src/fake/takes.cpp
          src/fake/bodies.cpp src/fake/placement.cpp src/fake/routine_performer.cpp src/fake/routine_take.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::io doppel::solve doppel::model)

doppel_add_library(walk
  SOURCES src/walk/walk_detector.cpp src/walk/walk_motion.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::model)

foreach(app doppel_fake doppel_solve doppel_eval doppel_body_shape)
  string(REPLACE "_" "-" exe ${app})
  add_executable(${exe} apps/${app}.cpp)
  target_link_libraries(${exe} PRIVATE doppel::fake doppel::io doppel::solve doppel::model)
  doppel_warnings(${exe})
endforeach()
foreach(exe doppel-fake doppel-solve doppel-eval doppel-body-shape)
  target_compile_definitions(${exe} PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endforeach()
# doppel-eval-calibration: the performer-calibration evaluation (issue 12);
# it runs doppel-solve as a program.
add_executable(doppel-eval-calibration apps/doppel_eval_calibration.cpp)
target_link_libraries(doppel-eval-calibration PRIVATE doppel::fake doppel::io doppel::solve doppel::model)
target_compile_definitions(doppel-eval-calibration PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
doppel_warnings(doppel-eval-calibration)
add_dependencies(doppel-eval-calibration doppel-solve)

doppel_add_benchmark(bench_solve SOURCES bench/bench_solve.cpp LIBS doppel::fake doppel::io doppel::solve)
if(TARGET bench_solve)
  target_compile_definitions(bench_solve PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endif()

doppel_add_benchmark(bench_physics SOURCES bench/bench_physics.cpp LIBS doppel::physics)
doppel_add_benchmark(bench_walk SOURCES bench/bench_walk.cpp LIBS doppel::walk doppel::fake doppel::io)
if(TARGET bench_walk)
  target_compile_definitions(bench_walk PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endif()

doppel_add_fuzzer(fuzz_bvh SOURCES fuzz/fuzz_bvh.cpp LIBS doppel::io
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/bvh)
doppel_add_fuzzer(fuzz_receiver SOURCES fuzz/fuzz_receiver.cpp LIBS doppel::io
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/host/corpus_receiver)
doppel_add_fuzzer(fuzz_marker_jsonl SOURCES fuzz/fuzz_marker_jsonl.cpp LIBS doppel::io
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/host/corpus_marker_jsonl)
if(TARGET fuzz_marker_jsonl)
  target_compile_definitions(fuzz_marker_jsonl PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endif()
# Posture JSONL (doppel-eval's input) and joint maps (--jointmap), issue 14.
doppel_add_fuzzer(fuzz_posture_jsonl SOURCES fuzz/fuzz_posture_jsonl.cpp LIBS doppel::io
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz-corpus/posture_jsonl)
doppel_add_fuzzer(fuzz_joint_map SOURCES fuzz/fuzz_joint_map.cpp LIBS doppel::io
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz-corpus/joint_map)
if(TARGET fuzz_joint_map)
  target_compile_definitions(fuzz_joint_map PRIVATE DOPPEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# control: the avatar control framework (tracking controllers, coordinator,
# reactions, opponent); pure, no I/O.
doppel_add_library(control
  SOURCES src/control/tracking.cpp src/control/input_buffer.cpp src/control/balance.cpp
          src/control/motion_clip.cpp src/control/reaction_db.cpp src/control/reaction_weights.cpp
          src/control/impact.cpp src/control/opponent.cpp src/control/coordinator.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::walk doppel::physics doppel::solve doppel::model)
# The eq. 5 scan vectorises (square roots included) only without errno and
# with the dynamic cost model (-O2 uses the "very cheap" one).
# -fvect-cost-model is gcc's; clang (the sanitizer/fuzz build) has no such
# flag (there the loop gets clang's own vectoriser cost model).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/control/reaction_db.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fvect-cost-model=dynamic")
else()
  set_source_files_properties(src/control/reaction_db.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
endif()
# control_files: the control library's I/O edge (clips, sidecars, the
# reaction index, HITS.jsonl).
doppel_add_library(control_files
  SOURCES src/control/library_files.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::control doppel::io)
# Scripted hits (HITS.jsonl, doppel-host --hits), issue 14.
doppel_add_fuzzer(fuzz_hits SOURCES fuzz/fuzz_hits.cpp LIBS doppel::control_files
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz-corpus/hits)
add_executable(doppel-host apps/doppel_host.cpp)
target_link_libraries(doppel-host PRIVATE doppel::control_files doppel::control doppel::fake doppel::io doppel::solve doppel::model)
target_compile_definitions(doppel-host PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
doppel_warnings(doppel-host)
doppel_add_benchmark(bench_control SOURCES bench/bench_control.cpp
  LIBS doppel::control_files doppel::control doppel::fake)
if(TARGET bench_control)
  target_compile_definitions(bench_control PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endif()
# physics/ragdoll + doppel-gen-reactions: only with MuJoCo (libmujoco-dev).
# Found by hand: Debian 12's mujocoConfig.cmake names an include folder
# (libqhull_r) that the package does not install.
find_library(MUJOCO_LIBRARY mujoco)
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
if(MUJOCO_LIBRARY AND MUJOCO_INCLUDE_DIR)
  doppel_add_library(ragdoll
    SOURCES src/physics/ragdoll.cpp
    PUBLIC_INCLUDE ${HOST_SRC}
    LIBS doppel::physics doppel::model
    PRIVATE_LIBS ${MUJOCO_LIBRARY})
  target_include_directories(doppel_ragdoll SYSTEM PRIVATE ${MUJOCO_INCLUDE_DIR})
  add_executable(doppel-gen-reactions apps/doppel_gen_reactions.cpp)
  target_link_libraries(doppel-gen-reactions PRIVATE doppel::ragdoll doppel::io doppel::model
    nlohmann_json::nlohmann_json)
  target_compile_definitions(doppel-gen-reactions PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  doppel_warnings(doppel-gen-reactions)
else()
  message(STATUS "MuJoCo not found: doppel-gen-reactions is not built (apt-get install libmujoco-dev)")
endif()
# render/: the OpenGL 3.3 renderer and the HUD (doppel::render), and
# doppel-render, which draws recorded postures. GL entry points come from
# glvnd's libOpenGL (no loader), contexts from EGL (headless) or GLFW.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glfw3 3.3 REQUIRED)
find_package(PNG REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
doppel_add_library(render
  SOURCES src/render/camera_math.cpp src/render/follow_camera.cpp src/render/scene_geometry.cpp
          src/render/image.cpp src/render/context.cpp src/render/renderer.cpp src/render/hud.cpp
          src/render/video_writer.cpp src/render/posture_scene.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::io doppel::model
  PRIVATE_LIBS OpenGL::OpenGL OpenGL::EGL glfw PkgConfig::IMGUI PNG::PNG ${CMAKE_DL_LIBS})
add_executable(doppel-render apps/doppel_render.cpp)
target_compile_definitions(doppel-render PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(doppel-render PRIVATE doppel::render doppel::io doppel::model glfw)
doppel_warnings(doppel-render)
doppel_add_benchmark(bench_render SOURCES bench/bench_render.cpp LIBS doppel::render doppel::model)
# app/: doppel-host's session (marker frames -> calibration -> solver ->
# controller -> render frames and log lines), the thread hand-off, the
# fixed-step clock, the keyboard map and the box panel. Pure but for the
# GLFW key codes (a header).
doppel_add_library(app
  SOURCES src/app/session.cpp src/app/log_line.cpp src/app/keys.cpp src/app/fixed_step.cpp
          src/app/box_monitor.cpp
  PUBLIC_INCLUDE ${HOST_SRC}
  LIBS doppel::control doppel::render doppel::io doppel::solve doppel::model
  PRIVATE_LIBS glfw)
find_package(Threads REQUIRED)
target_link_libraries(doppel-host PRIVATE doppel::app doppel::render glfw Threads::Threads)
doppel_add_benchmark(bench_app SOURCES bench/bench_app.cpp
  LIBS doppel::app doppel::control_files doppel::fake doppel::render)
if(TARGET bench_app)
  target_compile_definitions(bench_app PRIVATE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endif()
