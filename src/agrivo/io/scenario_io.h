#pragma once
// Simulation scenario files (YAML) and the photo textures they name. The keys, their
// defaults and units are listed in docs/simulator.md. Degrees appear in the files
// (`*_deg`), radians inside sim::Scenario.
//
//   base: lathe-sugar-beet-flat   # optional: start from a named scenario
//   seed: 7
//   sensor: {rate_hz: 5, shutter_s: 0.004, blur_samples: 5}
//   path:
//     segments:
//       - {kind: straight, distance_m: 0.7, speed_mps: 0.1}
//
// Keys left out keep the value of the base (or of sim::Scenario's defaults); a list given
// (cameras, segments, dropped frames, moving objects) replaces the base's list, except that
// camera entries are merged into the base's camera of the same index. Unknown keys, wrong
// types and out-of-range values are IoErrors naming the file and the line.

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "agrivo/sim/scenario.h"

namespace agrivo {

/// Reads a scenario file. A relative photo path is taken relative to the file's folder
/// (and stored absolute). The result is validated. Throws IoError(file, line, ...).
sim::Scenario readScenarioYaml(const std::filesystem::path& path);

/// Parses scenario YAML text; file_name is used in messages, base_dir resolves relative photo
/// paths (empty: the current directory). Throws IoError.
sim::Scenario parseScenarioYaml(const std::string& text,
                                const std::string& file_name = "<scenario>",
                                const std::filesystem::path& base_dir = {});

/// Every field of a scenario as YAML (readable back by parseScenarioYaml, no `base`).
std::string scenarioToYaml(const sim::Scenario& scenario);

/// Writes scenarioToYaml() to a file. Throws IoError when it cannot be written.
void writeScenarioYaml(const std::filesystem::path& path, const sim::Scenario& scenario);

/// A scenario by catalogue name (sim::namedScenario) or from a YAML file (a path ending in
/// .yaml / .yml, or any existing file). Throws IoError / InvalidArgument.
sim::Scenario loadScenario(const std::string& name_or_file);

/// The photo texture of a "photo" ground (cv::imread, as stored: gray or BGR); an empty Mat
/// when the ground is not a photo. Throws IoError when the file cannot be read.
cv::Mat loadScenarioPhoto(const sim::Scenario& scenario);

}  // namespace agrivo
