#pragma once
// MonoGroundOptions from and to YAML. The file is a flat map whose keys are the option names
// of agrivo/odometry/mono_ground.h (e.g. `method: seed`, `grid_cols: 16`,
// `max_ground_range_m: 3.0`); every key is optional and overrides the base options.
//
//   method: keyframe            # or seed
//   patch_px: 11
//   estimate_attitude: true

#include <filesystem>
#include <string>

#include "agrivo/odometry/mono_ground.h"

namespace agrivo {

/// Reads the options in `yaml` over `base`. An unknown key, a value of the wrong type or out of
/// range (MonoGroundOptions::isValid) or malformed YAML throws IoError naming the file, the
/// line and the key.
MonoGroundOptions readMonoGroundOptions(const std::filesystem::path& yaml, MonoGroundOptions base);

/// Parses YAML text (file_name only for messages); same rules as readMonoGroundOptions.
MonoGroundOptions parseMonoGroundOptions(const std::string& text, const std::string& file_name,
                                         MonoGroundOptions base);

/// Every option as YAML, one key per line with its meaning as a comment; parsing it gives the
/// same options back.
std::string monoGroundOptionsToYaml(const MonoGroundOptions& options);

}  // namespace agrivo
