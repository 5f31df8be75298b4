# common/: the C11 wire protocol shared by the box and the host. No dependencies.
doppel_add_library(common
  SOURCES src/crc32c.c src/wire.c src/image_assembly.c src/calib_check.c src/markerset_check.c
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  LIBS m)

doppel_add_benchmark(bench_wire SOURCES bench/bench_wire.cpp LIBS doppel::common)
