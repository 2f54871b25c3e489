cmake_minimum_required(VERSION 3.25)
project(agrivo VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Ground-referenced visual odometry for agricultural robots")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AGRIVO_WERROR "Treat compiler warnings as errors" OFF)
option(AGRIVO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AGRIVO_BUILD_TESTS "Build the tests" ON)
option(AGRIVO_BUILD_BENCH "Build the benchmarks" ON)
option(AGRIVO_BUILD_APPS "Build the agrivo command-line program" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(AgrivoHelpers)
include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d video)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)

# Where the real test data lives (never copied into the repository).
set(AGRIVO_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the real data sets (shared/data)")

add_subdirectory(src/agrivo)
if(AGRIVO_BUILD_APPS)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  if(TARGET agrivo_io AND TARGET agrivo_eval)
    add_subdirectory(apps/agrivo)
  endif()
endif()
if(AGRIVO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(AGRIVO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# ---- installable CMake package: find_package(agrivo) ----
include(CMakePackageConfigHelpers)
install(EXPORT agrivoTargets NAMESPACE agrivo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agrivo)
configure_package_config_file(cmake/agrivoConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/agrivoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agrivo)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/agrivoConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/agrivoConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/agrivoConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/agrivo)
