# Calibration: camera intrinsics (chessboard / circle grid), stereo rigs and the camera's pose
# over the ground. Pure computation on images and corner lists (no file access: io writes the
# sensor.yaml files); uses OpenCV calib3d and the odometry module (drive-based refinement).
file(GLOB AGRIVO_CALIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT AGRIVO_CALIB_SOURCES)
  message(STATUS "agrivo: module calib has no sources yet")
  return()
endif()
agrivo_add_library(calib
  SOURCES ${AGRIVO_CALIB_SOURCES}
  PUBLIC_DEPS agrivo::odometry agrivo::camera agrivo::geometry opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d)
