// agrivo: ground-referenced visual odometry for agricultural robots.
// Exit codes: 0 success, 2 usage error, 1 any other failure. Errors go to stderr.

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "agrivo/core/error.h"
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "agrivo - ground-referenced visual odometry for agricultural robots.\n"
      "Turns camera images of the ground into the vehicle's planar motion (x, y, heading).\n"
      "Run 'agrivo COMMAND --help' for the options of a command."};
  app.name("agrivo");
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("agrivo 0.1.0"));
  app.get_formatter()->column_width(34);

  agrivo::cli::Context ctx;
  agrivo::cli::addEvalCommand(app, ctx);
  agrivo::cli::addInfoCommand(app, ctx);
  agrivo::cli::addSimulateCommand(app, ctx);
  agrivo::cli::addOdometryCommand(app, ctx);
  agrivo::cli::addCalibrateCommand(app, ctx);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);  // prints help, 0
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11 uses codes 100-127 for parse errors; agrivo reports every usage error as 2.
    app.exit(e);
    return 2;
  } catch (const agrivo::Error& e) {
    std::cerr << "agrivo: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "agrivo: internal error: " << e.what() << "\n";
    return 1;
  }
  return ctx.exit_code;
}
