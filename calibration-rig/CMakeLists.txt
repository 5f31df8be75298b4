# calibration-rig/: doppel-calib (AprilTag boards, detection, multi-camera
# bundle adjustment, reports). C++17; depends on OpenCV, libapriltag, Ceres,
# cairo and nlohmann-json, not on firmware/ or host/.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Ceres REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# pkg-config's apriltag.pc omits libapriltag-utils, which holds image_u8_*.
find_library(APRILTAG_LIB apriltag REQUIRED)
find_library(APRILTAG_UTILS_LIB apriltag-utils REQUIRED)

doppel_add_library(calib
  SOURCES
    src/board.cpp
    src/calibration_io.cpp
    src/camera_model.cpp
    src/detect.cpp
    src/image_io.cpp
    src/report.cpp
    src/solve.cpp
    src/strict_json.cpp
    src/synth.cpp
  PUBLIC_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include
  LIBS ${OpenCV_LIBS} Eigen3::Eigen Ceres::ceres nlohmann_json::nlohmann_json
       ${APRILTAG_LIB} ${APRILTAG_UTILS_LIB}
  PRIVATE_LIBS PkgConfig::CAIRO doppel::common)

add_executable(doppel-calib apps/doppel_calib.cpp)
target_link_libraries(doppel-calib PRIVATE doppel::calib)
doppel_warnings(doppel-calib)
