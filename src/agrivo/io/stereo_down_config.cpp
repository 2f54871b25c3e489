#include "agrivo/io/stereo_down_config.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

#include "agrivo/core/error.h"

namespace agrivo {
namespace {

struct Field {
  const char* key;
  std::function<void(const YAML::Node&, StereoDownOptions&)> read;  // throws YAML exceptions
  std::function<std::string(const StereoDownOptions&)> write;
};

std::string fmtDouble(double v) {
  std::ostringstream os;
  os << std::setprecision(std::numeric_limits<double>::max_digits10) << v;
  return os.str();
}

template <typename T>
Field field(const char* key, T StereoDownOptions::*member) {
  Field f;
  f.key = key;
  f.read = [member](const YAML::Node& n, StereoDownOptions& o) { o.*member = n.as<T>(); };
  f.write = [member](const StereoDownOptions& o) {
    if constexpr (std::is_same_v<T, bool>) return std::string(o.*member ? "true" : "false");
    else if constexpr (std::is_same_v<T, double>) return fmtDouble(o.*member);
    else return std::to_string(o.*member);
  };
  return f;
}

const std::vector<Field>& fields() {
  using O = StereoDownOptions;
  static const std::vector<Field> f = {
      field("window_size", &O::window_size),
      field("windows_x", &O::windows_x),
      field("windows_y", &O::windows_y),
      field("grid_extent", &O::grid_extent),
      field("min_texture_std", &O::min_texture_std),
      field("predict_motion", &O::predict_motion),
      field("search_radius_px", &O::search_radius_px),
      field("initial_search_radius_px", &O::initial_search_radius_px),
      field("coarse_search_scale", &O::coarse_search_scale),
      field("coarse_window_size", &O::coarse_window_size),
      field("initial_coarse_to_fine", &O::initial_coarse_to_fine),
      field("initial_fine_radius_px", &O::initial_fine_radius_px),
      field("missing_frame_search_growth", &O::missing_frame_search_growth),
      field("missing_frame_ratio", &O::missing_frame_ratio),
      field("keyframes", &O::keyframes),
      field("keyframe_min_fraction", &O::keyframe_min_fraction),
      field("keyframe_min_peak", &O::keyframe_min_peak),
      field("min_height_m", &O::min_height_m),
      field("max_height_m", &O::max_height_m),
      field("disparity_search_radius_px", &O::disparity_search_radius_px),
      field("keyframe_disparity_radius_px", &O::keyframe_disparity_radius_px),
      field("disparity_rows_px", &O::disparity_rows_px),
      field("max_disparity_y_px", &O::max_disparity_y_px),
      field("stereo_lr_check_px", &O::stereo_lr_check_px),
      field("strict_stereo_peaks", &O::strict_stereo_peaks),
      field("gate_range", &O::gate_range),
      field("gate_distance_weight", &O::gate_distance_weight),
      field("min_peak", &O::min_peak),
      field("refine_iterations", &O::refine_iterations),
      field("estimate_heading", &O::estimate_heading),
      field("outlier_threshold_sigma", &O::outlier_threshold_sigma),
      field("outlier_threshold_m", &O::outlier_threshold_m),
      field("mono_depth_free_yaw", &O::mono_depth_free_yaw),
      field("min_windows", &O::min_windows),
      field("direct_refinement", &O::direct_refinement),
      field("direct_fast_path", &O::direct_fast_path),
      field("direct_keyframe_rms_ratio", &O::direct_keyframe_rms_ratio),
      field("direct_disparity_prior", &O::direct_disparity_prior),
      field("direct_cell_px", &O::direct_cell_px),
      field("direct_stereo_window", &O::direct_stereo_window),
      field("direct_min_gradient", &O::direct_min_gradient),
      field("direct_highpass_sigma", &O::direct_highpass_sigma),
      field("max_tilt_deg", &O::max_tilt_deg),
      field("speed_warning_fraction", &O::speed_warning_fraction),
  };
  return f;
}

int lineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

}  // namespace

StereoDownOptions parseStereoDownOptions(const std::string& text, StereoDownOptions base,
                                         const std::string& file_name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw IoError(file_name, e.mark.line >= 0 ? e.mark.line + 1 : 0, "malformed YAML: " + e.msg);
  }
  if (root.IsNull()) return base;
  if (!root.IsMap()) throw IoError(file_name, lineOf(root), "expected a map of option keys");
  if (const YAML::Node p = root["preset"]) {
    const std::string name = p.IsScalar() ? p.Scalar() : "";
    if (name == "seed") base = StereoDownOptions::seedPreset();
    else if (name == "default") base = StereoDownOptions::defaultPreset();
    else throw IoError(file_name, lineOf(p), "key 'preset': expected seed or default, got '" + name + "'");
  }
  std::string bad_key;
  int bad_line = 0;
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (key == "preset") continue;
    const Field* f = nullptr;
    for (const Field& c : fields())
      if (key == c.key) f = &c;
    if (!f) {
      std::string list;
      for (const Field& c : fields()) list += (list.empty() ? "" : ", ") + std::string(c.key);
      throw IoError(file_name, lineOf(it->first),
                    "unknown key '" + key + "' (known: preset, " + list + ")");
    }
    const StereoDownOptions before = base;
    try {
      if (!it->second.IsScalar()) throw YAML::Exception(it->second.Mark(), "not a scalar");
      f->read(it->second, base);
    } catch (const YAML::Exception&) {
      throw IoError(file_name, lineOf(it->second),
                    "key '" + key + "': bad value '" +
                        (it->second.IsScalar() ? it->second.Scalar() : std::string("<not a scalar>")) +
                        "' (expected the type of " + f->write(before) + ")");
    }
    // Options are checked together at the end (one key may be valid only with a later one,
    // e.g. estimate_heading with min_windows); remember the key that first broke them.
    if (bad_key.empty() && before.isValid() && !base.isValid()) {
      bad_key = key;
      bad_line = lineOf(it->second);
    }
  }
  std::string why;
  if (!base.isValid(&why)) {
    if (!bad_key.empty()) throw IoError(file_name, bad_line, "key '" + bad_key + "': " + why);
    throw IoError(file_name, 0, "invalid options: " + why);
  }
  return base;
}

StereoDownOptions readStereoDownOptions(const std::filesystem::path& yaml, StereoDownOptions base) {
  std::ifstream in(yaml);
  if (!in) throw IoError(yaml.string(), 0, "cannot open the options file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseStereoDownOptions(ss.str(), base, yaml.string());
}

std::string stereoDownOptionsToYaml(const StereoDownOptions& options) {
  std::ostringstream os;
  os << "# agrivo StereoDownOptions (docs/odometry_stereo.md)\n";
  for (const Field& f : fields()) os << f.key << ": " << f.write(options) << "\n";
  return os.str();
}

}  // namespace agrivo
