# Cross build for the box (arm64) on a Debian 12 amd64 machine with
# crossbuild-essential-arm64, qemu-user and the :arm64 -dev packages
# (multiarch; scripts/install-deps adds them). Use with DOPPEL_BOX_ONLY=ON:
#
#   cmake -S . -B build-arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-aarch64.cmake \
#         -DDOPPEL_BOX_ONLY=ON -DDOPPEL_BENCH=OFF
#
# Tests run under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# Multiarch: the arm64 libraries live in /usr/lib/aarch64-linux-gnu, the
# headers in /usr/include (searched by the Debian cross compilers).
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# Never pick up the build machine's libraries or package files.
set(CMAKE_IGNORE_PATH /usr/lib/x86_64-linux-gnu /lib/x86_64-linux-gnu
    /usr/lib/x86_64-linux-gnu/cmake /usr/lib/x86_64-linux-gnu/pkgconfig)
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64)
