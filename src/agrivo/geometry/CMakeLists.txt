agrivo_add_library(geometry
  SOURCES se2.cpp se3.cpp trajectory.cpp
  PUBLIC_DEPS agrivo::core Eigen3::Eigen)
