# firmware/: the box vision pipeline (pure C11), its camera simulator, tools
# and benchmarks. Depends on common/ only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
find_package(PNG REQUIRED)

# Atomic output files (temporary beside the target, renamed on success):
# every file the daemon and the tools write.
doppel_add_library(fileio
  SOURCES src/io/atomic_file.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src)

doppel_add_library(vision
  SOURCES src/vision/blob.c src/vision/blobfit.c src/vision/camera.c src/vision/json.c src/vision/calib_json.c
          src/vision/recon.c src/vision/hungarian.c src/vision/track.c src/vision/pipeline.c
          src/vision/markerset.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
  LIBS doppel::common doppel::fileio m
  PRIVATE_LIBS PkgConfig::CJSON)

doppel_add_library(sim
  SOURCES src/sim/sim.c src/sim/performer.c src/sim/sim_booth.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
  LIBS doppel::vision m)

# Hardware protocol codecs (pure C: no libusb, libgpiod or sockets): the
# booth bus messages and the candump log format, the FLEX3/TrackIR-family
# command and stripe tables, the sync-pulse schedule.
doppel_add_library(hw
  SOURCES src/hal/booth_bus.c src/hal/candump.c src/hal/candump_file.c src/hal/flex3_proto.c src/hal/sync_sched.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
  LIBS doppel::vision doppel::fileio m)

# Hardware abstraction: ops tables per device kind (cam, sync, bus), the
# backend registry and the simulated twins. With DOPPEL_HW_BACKENDS (top
# level option) the real backends are built too: each appends its sources to
# DOPPEL_HAL_SOURCES, its libraries to DOPPEL_HAL_LIBS and DOPPEL_HAVE_<X>
# (LIBUSB = flex3 cameras, GPIOD = sync/strobe, SOCKETCAN = booth bus) to
# DOPPEL_HAL_DEFINES, which puts it in the list in src/hal/registry.c.
set(DOPPEL_HAL_SOURCES src/hal/registry.c src/hal/cam.c src/hal/sync.c src/hal/bus.c
  src/hal/cam_sim.c src/hal/cam_images.c src/hal/sync_sim.c)
set(DOPPEL_HAL_LIBS doppel::vision doppel::sim doppel::hw doppel_tools_common Threads::Threads m)
find_package(Threads REQUIRED)
set(DOPPEL_HAL_DEFINES "")
# The booth bus's twin (socketpair, candump replay) and the candump
# recorder: no hardware, always built.
doppel_add_library(hal_bus_sim
  SOURCES src/hal/sim/bus_sim.c src/hal/bus_record.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
  LIBS doppel::hw Threads::Threads)
list(APPEND DOPPEL_HAL_LIBS doppel::hal_bus_sim)
list(APPEND DOPPEL_HAL_DEFINES DOPPEL_HAVE_BUS_SIM)
# sd_notify for the systemd unit (no libsystemd: one datagram).
doppel_add_library(notify
  SOURCES src/hal/linux/notify.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# The real backends: flex3 cameras (libusb), gpiod sync/strobe (libgpiod
# 1.6), SocketCAN booth bus (kernel headers only).
if(DOPPEL_HW_BACKENDS)
  pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
  pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod>=1.6)
  pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
  doppel_add_library(hal_linux
    SOURCES src/hal/linux/bus_socketcan.c src/hal/linux/sync_gpiod.c
            src/hal/linux/cam_flex3.c src/hal/linux/flex3_firmware.c
    PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
    LIBS doppel::hw PkgConfig::LIBUSB PkgConfig::GPIOD PkgConfig::SODIUM Threads::Threads)
  list(APPEND DOPPEL_HAL_LIBS doppel::hal_linux)
  list(APPEND DOPPEL_HAL_DEFINES DOPPEL_HAVE_SOCKETCAN DOPPEL_HAVE_GPIOD DOPPEL_HAVE_LIBUSB)
endif()
doppel_add_library(hal
  SOURCES ${DOPPEL_HAL_SOURCES}
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
  LIBS ${DOPPEL_HAL_LIBS})
target_compile_definitions(doppel_hal PRIVATE ${DOPPEL_HAL_DEFINES} _GNU_SOURCE)

# The daemon: its pure core (assembler, config, core, control, recording)
# and the main loop (daemon.c), as a library so the latency benchmark can
# run it in-process; doppel-capd is main() around it.
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
doppel_add_library(capd
  SOURCES src/app/assembler.c src/app/booth.c src/app/config.c src/app/core.c src/app/control.c
          src/app/recording.c src/app/session.c src/app/log.c src/app/daemon.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/src
  LIBS doppel::hal doppel::hw doppel::notify doppel::vision doppel::fileio doppel::common PkgConfig::INIH PkgConfig::SODIUM
       PkgConfig::CJSON)
target_compile_definitions(doppel_capd PRIVATE _GNU_SOURCE DOPPEL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
add_executable(doppel-capd apps/doppel_capd.c)
target_link_libraries(doppel-capd PRIVATE doppel::capd)
doppel_warnings(doppel-capd)
# The control channel's client (status, settings, snapshots, uploads).
add_executable(doppel-capctl apps/doppel_capctl.c)
target_link_libraries(doppel-capctl PRIVATE doppel::capd doppel_tools_common)
target_compile_definitions(doppel-capctl PRIVATE _GNU_SOURCE)
doppel_warnings(doppel-capctl)

# Command-line tools (I/O lives here, not in the libraries).
add_library(doppel_tools_common STATIC tools/image_io.c tools/cli.c tools/jsonl.c tools/out_file.c tools/frame_folder.c)
target_include_directories(doppel_tools_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(doppel_tools_common PUBLIC doppel::vision doppel::fileio PNG::PNG m)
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

# doppel-capd's latency (frames available / sync edge -> datagram sent),
# the daemon run in-process with the sim camera.
doppel_add_benchmark(bench_capd
  SOURCES bench/bench_capd.cpp
  LIBS doppel::capd)
if(TARGET bench_capd)
  target_compile_definitions(bench_capd PRIVATE DOPPEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# libFuzzer targets for what comes from outside: calibration and marker-set
# files, and stripe records from cameras (clang + DOPPEL_FUZZ only).
doppel_add_fuzzer(firmware_image
  SOURCES fuzz/fuzz_image.c
  LIBS doppel_tools_common
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/fuzz/image)
foreach(f calib markerset stripes)
  doppel_add_fuzzer(firmware_${f}
    SOURCES fuzz/fuzz_${f}.c
    LIBS doppel::vision
    CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/fuzz/${f})
endforeach()
# Camera bulk-in transfers (flex3 decoder -> blob merging) and candump log
# lines (booth bus recordings and replays).
doppel_add_fuzzer(firmware_flex3
  SOURCES fuzz/fuzz_flex3.c
  LIBS doppel::hw doppel::vision
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/fuzz/flex3)
doppel_add_fuzzer(firmware_candump
  SOURCES fuzz/fuzz_candump.c
  LIBS doppel::hw
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fixtures/firmware/fuzz/candump)
# doppel-capd's own parsers (issue 14): the configuration file (INI) and the
# sim's fault list, recordings (--replay), and the control channel (what
# anyone on the booth network can send). Seeds under tests/fuzz-corpus/.
foreach(f config recording control)
  doppel_add_fuzzer(fuzz_capd_${f}
    SOURCES fuzz/fuzz_capd_${f}.c
    LIBS doppel::capd
    CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz-corpus/capd_${f})
endforeach()
