#pragma once
// The agrivo command-line program: one binary, one file per subcommand. Each addXxx()
// registers a subcommand on the root app; its callback maps flags onto library option
// structs, runs, prints, and stores its exit code in ctx.exit_code. Library errors
// (agrivo::Error and derived) propagate to main(), which prints them and returns 1.

#include <CLI/CLI.hpp>

namespace agrivo::cli {

struct Context {
  int exit_code = 0;  ///< set by the subcommand that ran (0 success, 1 failure)
};

void addEvalCommand(CLI::App& app, Context& ctx);  // cmd_eval.cpp
void addInfoCommand(CLI::App& app, Context& ctx);  // cmd_info.cpp
void addSimulateCommand(CLI::App& app, Context& ctx);  // cmd_simulate.cpp
void addOdometryCommand(CLI::App& app, Context& ctx);  // cmd_odometry.cpp
void addCalibrateCommand(CLI::App& app, Context& ctx);  // cmd_calibrate.cpp

}  // namespace agrivo::cli
