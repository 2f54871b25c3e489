# The single command-line program, build/bin/agrivo. One .cpp per subcommand.
file(GLOB AGRIVO_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(agrivo ${AGRIVO_CLI_SOURCES})
target_link_libraries(agrivo PRIVATE agrivo::io agrivo::eval agrivo::odometry CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
if(TARGET agrivo::calib)
  target_link_libraries(agrivo PRIVATE agrivo::calib)
endif()
agrivo_set_warnings(agrivo)
install(TARGETS agrivo EXPORT agrivoTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
