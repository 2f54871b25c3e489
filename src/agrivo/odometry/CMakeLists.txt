# Visual odometers: the mono ground-plane odometer (seed 000) and the downward stereo odometer
# (seed 001). Pure computation: images in, result objects out, no file access and no printing
# (options are read from YAML by io, sequences are fed by the caller).
file(GLOB AGRIVO_ODOMETRY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
agrivo_add_library(odometry
  SOURCES ${AGRIVO_ODOMETRY_SOURCES}
  PUBLIC_DEPS agrivo::camera agrivo::geometry agrivo::core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_video)
