# Trajectory evaluation. Pure computation: no file access (io reads the trajectories).
file(GLOB AGRIVO_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT AGRIVO_EVAL_SOURCES)
  message(STATUS "agrivo: module eval has no sources yet")
  return()
endif()
agrivo_add_library(eval
  SOURCES ${AGRIVO_EVAL_SOURCES}
  PUBLIC_DEPS agrivo::geometry)
