agrivo_add_library(core
  SOURCES error.cpp time.cpp
  PUBLIC_DEPS fmt::fmt)
