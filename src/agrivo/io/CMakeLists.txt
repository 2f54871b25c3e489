# The only module that touches files.
file(GLOB AGRIVO_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT AGRIVO_IO_SOURCES)
  message(STATUS "agrivo: module io has no sources yet")
  return()
endif()
agrivo_add_library(io
  SOURCES ${AGRIVO_IO_SOURCES}
  PUBLIC_DEPS agrivo::camera agrivo::geometry agrivo::sim agrivo::odometry opencv_core
  PRIVATE_DEPS yaml-cpp opencv_imgproc opencv_imgcodecs opencv_videoio Threads::Threads)
