// agrivo odometry: placeholder while the odometers are being written.
#include "commands.h"

namespace agrivo::cli {
void addOdometryCommand(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("odometry", "Visual odometry of a recorded sequence");
  cmd->callback([&ctx] { ctx.exit_code = 1; });
}
}  // namespace agrivo::cli
