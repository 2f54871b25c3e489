# Calibration: camera intrinsics (chessboard / circle grid / ChArUco), stereo rigs and the
# camera's pose over the ground. Pure computation on images and corner lists (no file access:
# io writes the sensor.yaml files); uses OpenCV calib3d and the odometry module (drive-based
# refinement). ChArUco boards need OpenCV's aruco module (opencv_contrib): used when present.
file(GLOB AGRIVO_CALIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT AGRIVO_CALIB_SOURCES)
  message(STATUS "agrivo: module calib has no sources yet")
  return()
endif()
agrivo_add_library(calib
  SOURCES ${AGRIVO_CALIB_SOURCES}
  PUBLIC_DEPS agrivo::odometry agrivo::camera agrivo::geometry opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d fmt::fmt)
if(TARGET opencv_aruco)
  target_link_libraries(agrivo_calib PRIVATE opencv_aruco)
  target_compile_definitions(agrivo_calib PRIVATE AGRIVO_HAVE_ARUCO=1)
  message(STATUS "agrivo: calib detects ChArUco boards (OpenCV aruco found)")
else()
  message(STATUS "agrivo: calib without ChArUco (OpenCV aruco module not found)")
endif()
