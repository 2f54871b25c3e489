// agrivo calibrate: placeholder while the calibration module is being written.
#include "commands.h"

namespace agrivo::cli {
void addCalibrateCommand(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("calibrate", "Camera, stereo and camera-to-ground calibration");
  cmd->callback([&ctx] { ctx.exit_code = 1; });
}
}  // namespace agrivo::cli
