# Ground-scene simulator: materials, terrain, rendering, sensor effects, trajectories.
# Depends on camera/geometry/core only (never on odometry or eval); no file access (the
# texture images and scenario files are read by io and handed over as data).
file(GLOB AGRIVO_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT AGRIVO_SIM_SOURCES)
  message(STATUS "agrivo: module sim has no sources yet")
  return()
endif()
agrivo_add_library(sim
  SOURCES ${AGRIVO_SIM_SOURCES}
  PUBLIC_DEPS agrivo::camera agrivo::geometry opencv_core
  PRIVATE_DEPS opencv_imgproc Threads::Threads)
