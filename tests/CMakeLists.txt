# One folder per module, mirroring src/agrivo/. Each folder's CMakeLists.txt adds its tests
# with agrivo_add_test(). Tests write what they generate under ${CMAKE_BINARY_DIR}/test_tmp.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_tmp)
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
