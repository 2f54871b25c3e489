file(GLOB AGRIVO_CAMERA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT AGRIVO_CAMERA_SOURCES)
  message(STATUS "agrivo: module camera has no sources yet")
  return()
endif()
agrivo_add_library(camera
  SOURCES ${AGRIVO_CAMERA_SOURCES}
  PUBLIC_DEPS agrivo::geometry opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d)
