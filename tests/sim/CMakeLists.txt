# Tests of the simulator. While the agrivo::sim library target does not exist yet (its
# module is not added by src/agrivo/CMakeLists.txt, or agrivo::camera has no sources), the
# material tests compile the material sources directly.
if(TARGET agrivo::sim)
  agrivo_add_test(test_sim_material SOURCES test_material.cpp test_material_photo.cpp
                  DEPS agrivo::sim opencv_imgcodecs)
else()
  file(GLOB AGRIVO_SIM_MATERIAL_SOURCES CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/src/agrivo/sim/material_*.cpp)
  agrivo_add_test(test_sim_material
                  SOURCES test_material.cpp test_material_photo.cpp ${AGRIVO_SIM_MATERIAL_SOURCES}
                  DEPS agrivo::core opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads)
  target_include_directories(test_sim_material PRIVATE ${PROJECT_SOURCE_DIR}/src)
endif()
