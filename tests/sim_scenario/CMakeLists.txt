# Scenarios, the sequence simulator, the ASL writer, scenario files and agrivo simulate.
agrivo_add_test(test_sim_scenario SOURCES test_scenario.cpp
                DEPS agrivo::io agrivo::sim agrivo::camera opencv_imgproc opencv_video opencv_imgcodecs)
if(TARGET agrivo)
  target_compile_definitions(test_sim_scenario PRIVATE AGRIVO_CLI_PATH="$<TARGET_FILE:agrivo>")
  add_dependencies(test_sim_scenario agrivo)
endif()
