#pragma once
// StereoDownOptions as YAML: a flat map whose keys are the option fields' names
// (window_size: 31, predict_motion: true, ...), plus an optional `preset: seed | default`
// that replaces the base before the other keys apply.

#include <filesystem>
#include <string>

#include "agrivo/odometry/stereo_down.h"

namespace agrivo {

/// Reads options from a YAML file: every key given overrides `base`. Throws IoError naming the
/// file, the line and the key for an unknown key, a value of the wrong type, or a value out of
/// range (StereoDownOptions::isValid), and for a missing or malformed file.
StereoDownOptions readStereoDownOptions(const std::filesystem::path& yaml, StereoDownOptions base);

/// Parses options from YAML text (file_name is only used in error messages).
StereoDownOptions parseStereoDownOptions(const std::string& text, StereoDownOptions base,
                                         const std::string& file_name = "<string>");

/// Every option as YAML (one key per field, readable by readStereoDownOptions: round-trips).
std::string stereoDownOptionsToYaml(const StereoDownOptions& options);

}  // namespace agrivo
