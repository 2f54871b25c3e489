# One folder per module, mirroring src/agrivo/. Each folder's CMakeLists.txt adds its tests
# with agrivo_add_test(). Tests write what they generate under ${CMAKE_BINARY_DIR}/test_tmp.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_tmp)
set(AGRIVO_TEST_MODULES "core;geometry;camera;io;eval;sim;sim_render;sim_path;cli" CACHE STRING
    "Test folders to build (all by default)")
foreach(module ${AGRIVO_TEST_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
