# One folder per module, mirroring src/agrivo/. Each folder's CMakeLists.txt adds its tests
# with agrivo_add_test(). Tests write what they generate under ${CMAKE_BINARY_DIR}/test_tmp.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_tmp)
# GoogleTest, Eigen and OpenCV's core take about 2 s of every test source's compile; with
# AGRIVO_PCH (default ON) they are precompiled once, in the small executable agrivo_test_pch
# whose flags every test shares (an executable, so that its code model, -fPIE, is the tests'),
# and each test reuses that header (agrivo_add_test). A test source still includes what it
# uses itself, so that it also builds with -DAGRIVO_PCH=OFF.
option(AGRIVO_PCH "Precompile the headers the tests share (GoogleTest, Eigen, OpenCV core)" ON)
if(AGRIVO_PCH)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/test_pch_main.cpp
       "// The tests' precompiled header's own target (tests/CMakeLists.txt).\nint main() { return 0; }\n")
  add_executable(agrivo_test_pch ${CMAKE_CURRENT_BINARY_DIR}/test_pch_main.cpp)
  target_link_libraries(agrivo_test_pch PRIVATE GTest::gtest Eigen3::Eigen opencv_core)
  target_compile_features(agrivo_test_pch PRIVATE cxx_std_20)
  agrivo_test_definitions(agrivo_test_pch)
  agrivo_set_warnings(agrivo_test_pch)
  target_precompile_headers(agrivo_test_pch PRIVATE <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry>
                            <opencv2/core.hpp>)
endif()
# -DAGRIVO_TEST_MODULES="io;cli" builds only some test folders (all by default).
set(AGRIVO_ALL_TEST_MODULES core geometry camera io eval sim sim_render sim_path sim_scenario
    odometry odometry_mono odometry_stereo calib cli)
if(NOT AGRIVO_TEST_MODULES)
  set(AGRIVO_TEST_MODULES ${AGRIVO_ALL_TEST_MODULES})
endif()
foreach(module ${AGRIVO_TEST_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
