# Runs the built agrivo program as a user would: --help of every subcommand, exit codes,
# error messages. Only when the CLI is part of the build.
if(TARGET agrivo)
  agrivo_add_test(test_cli SOURCES test_cli.cpp test_cli_odometry.cpp DEPS agrivo::core)
  target_compile_definitions(test_cli PRIVATE AGRIVO_CLI_PATH="$<TARGET_FILE:agrivo>")
  add_dependencies(test_cli agrivo)
endif()
