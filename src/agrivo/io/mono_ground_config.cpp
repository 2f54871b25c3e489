#include "agrivo/io/mono_ground_config.h"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>
#include <type_traits>
#include <variant>
#include <vector>

#include "agrivo/core/error.h"

namespace agrivo {
namespace {

using Member = std::variant<int MonoGroundOptions::*, double MonoGroundOptions::*,
                            bool MonoGroundOptions::*, MonoGroundMethod MonoGroundOptions::*>;

struct Field {
  const char* key;
  Member member;
  const char* comment;
};

const std::vector<Field>& fields() {
  using O = MonoGroundOptions;
  static const std::vector<Field> f = {
      {"method", &O::method, "seed (seed 000 as published) or keyframe (agrivo's default)"},
      {"seed_box_width_px", &O::seed_box_width_px, "seed: search box width (px at 640x480)"},
      {"seed_box_height_px", &O::seed_box_height_px, "seed: search box height (px at 640x480)"},
      {"seed_box_row_px", &O::seed_box_row_px, "seed: search box centre row (px at 640x480)"},
      {"seed_box_col_px", &O::seed_box_col_px, "seed: search box centre column (px at 640x480)"},
      {"seed_features", &O::seed_features, "seed: features tracked"},
      {"seed_patch_px", &O::seed_patch_px, "seed: feature patch side (px, odd)"},
      {"seed_search_px", &O::seed_search_px, "seed: SSD search box side (px, odd)"},
      {"seed_distance_change_m", &O::seed_distance_change_m, "seed: significant pair-distance change (m)"},
      {"seed_window_sigma_px", &O::seed_window_sigma_px, "seed: SSD window, 0 uniform, else Gaussian sigma (px)"},
      {"seed_corner_quality", &O::seed_corner_quality, "seed: corner quality relative to the strongest"},
      {"seed_min_distance_px", &O::seed_min_distance_px, "seed: minimum distance between features (px)"},
      {"grid_cols", &O::grid_cols, "feature grid columns"},
      {"grid_rows", &O::grid_rows, "feature grid rows"},
      {"dense_grid_factor", &O::dense_grid_factor, "finer grid factor where much of the view is off-ground"},
      {"dense_below_inlier_fraction", &O::dense_below_inlier_fraction, "... when the inlier fraction falls below this"},
      {"max_ground_range_m", &O::max_ground_range_m, "ground used within this distance (m)"},
      {"border_px", &O::border_px, "image border kept free (px at 640x480)"},
      {"min_corner_response", &O::min_corner_response, "minimum Shi-Tomasi response"},
      {"patch_px", &O::patch_px, "tracked patch side (px, odd)"},
      {"klt_iterations", &O::klt_iterations, "patch tracker iterations at most"},
      {"klt_epsilon_px", &O::klt_epsilon_px, "patch tracker convergence (px)"},
      {"klt_max_residual", &O::klt_max_residual, "patch rejected above this RMS residual (grey levels)"},
      {"ransac_iterations", &O::ransac_iterations, "RANSAC hypotheses"},
      {"ransac_threshold_px", &O::ransac_threshold_px, "RANSAC inlier threshold (px)"},
      {"inlier_threshold_px", &O::inlier_threshold_px, "final fit inlier threshold (px)"},
      {"noise_weighted_fit", &O::noise_weighted_fit, "weight and test features by their expected tracking error"},
      {"ransac_threshold_sigma", &O::ransac_threshold_sigma, "RANSAC inlier threshold (sigmas of the tracking error)"},
      {"inlier_threshold_sigma", &O::inlier_threshold_sigma, "final fit inlier threshold (sigmas)"},
      {"tracking_noise_floor_px", &O::tracking_noise_floor_px, "floor of the expected tracking error (px)"},
      {"prefer_lowest_plane", &O::prefer_lowest_plane, "score RANSAC hypotheses minus the points below their plane"},
      {"below_plane_margin_m", &O::below_plane_margin_m, "... lower than the plane by this (m)"},
      {"fit_iterations", &O::fit_iterations, "Gauss-Newton iterations of the final fit"},
      {"estimate_attitude", &O::estimate_attitude, "estimate the camera's roll/pitch per frame"},
      {"attitude_prior_rad", &O::attitude_prior_rad, "prior sigma of roll/pitch (rad)"},
      {"min_inliers", &O::min_inliers, "fewer inliers: lost"},
      {"bev_enabled", &O::bev_enabled, "register texture-poor ground as a bird's-eye view"},
      {"bev_below_features", &O::bev_below_features, "... when a keyframe has fewer corners than this"},
      {"bev_length_m", &O::bev_length_m, "bird's-eye patch length along x (m)"},
      {"bev_width_m", &O::bev_width_m, "bird's-eye patch width across (m)"},
      {"bev_resolution_m", &O::bev_resolution_m, "bird's-eye pixel size on the ground (m)"},
      {"bev_highpass_m", &O::bev_highpass_m, "bird's-eye high-pass box size (m)"},
      {"bev_prefilter_sigma_px", &O::bev_prefilter_sigma_px, "image low-pass before the bird's-eye resampling (px, 0 none)"},
      {"bev_keep_fraction", &O::bev_keep_fraction, "fraction of bird's-eye samples used (strongest gradients)"},
      {"bev_iterations", &O::bev_iterations, "Gauss-Newton iterations of the registration"},
      {"bev_keyframe_distance_m", &O::bev_keyframe_distance_m, "new bird's-eye keyframe after this distance (m)"},
      {"bev_keyframe_angle_rad", &O::bev_keyframe_angle_rad, "... or this turn (rad)"},
      {"bev_corner_check_keyframes", &O::bev_corner_check_keyframes, "bird's-eye keyframes: look for corners on every this many"},
      {"keyframe_min_fraction", &O::keyframe_min_fraction, "new keyframe below this inlier fraction"},
      {"keyframe_min_inliers", &O::keyframe_min_inliers, "new keyframe below this many inliers"},
      {"predict_motion", &O::predict_motion, "constant-velocity prediction from the stamps"},
      {"max_speed_mps", &O::max_speed_mps, "fastest plausible speed (m/s)"},
      {"max_turn_rate_rps", &O::max_turn_rate_rps, "fastest plausible turn rate (rad/s)"},
      {"coarse_start", &O::coarse_start, "scan planar motions when no motion is known (first pair, after a loss)"},
      {"coarse_forward_min_m", &O::coarse_forward_min_m, "... forward motions scanned from (m)"},
      {"coarse_forward_max_m", &O::coarse_forward_max_m, "... to (m)"},
      {"coarse_forward_step_m", &O::coarse_forward_step_m, "... in steps of (m)"},
      {"coarse_yaw_max_rad", &O::coarse_yaw_max_rad, "... heading changes scanned within +- (rad)"},
      {"coarse_yaw_step_rad", &O::coarse_yaw_step_rad, "... in steps of (rad)"},
      {"coarse_iterations", &O::coarse_iterations, "... patch tracker iterations per candidate"},
      {"min_mean_grey", &O::min_mean_grey, "darker frames are black (lost)"},
      {"max_mean_grey", &O::max_mean_grey, "brighter frames are saturated (lost)"},
      {"min_grey_std", &O::min_grey_std, "less contrast: no texture (lost)"},
  };
  return f;
}

int lineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

std::string num(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

}  // namespace

MonoGroundOptions parseMonoGroundOptions(const std::string& text, const std::string& file_name,
                                         MonoGroundOptions o) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw IoError(file_name, e.mark.line >= 0 ? e.mark.line + 1 : 0, "malformed YAML: " + e.msg);
  }
  if (root.IsNull()) return o;
  if (!root.IsMap()) throw IoError(file_name, lineOf(root), "expected a map of mono odometer options");
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.Scalar();
    const YAML::Node val = it->second;
    const Field* field = nullptr;
    for (const Field& f : fields())
      if (key == f.key) field = &f;
    if (!field) throw IoError(file_name, lineOf(it->first), "unknown mono odometer option '" + key + "'");
    if (!val.IsScalar())
      throw IoError(file_name, lineOf(val), "option '" + key + "': expected a single value");
    const std::string s = val.Scalar();
    try {
      std::visit(
          [&](auto m) {
            using T = std::remove_cvref_t<decltype(o.*m)>;
            if constexpr (std::is_same_v<T, MonoGroundMethod>) {
              if (s == "seed") o.*m = MonoGroundMethod::kSeed;
              else if (s == "keyframe" || s == "default") o.*m = MonoGroundMethod::kKeyframe;
              else throw YAML::Exception(val.Mark(), "expected seed or keyframe");
            } else {
              o.*m = val.as<T>();
            }
          },
          field->member);
    } catch (const YAML::Exception&) {
      throw IoError(file_name, lineOf(val), "option '" + key + "': bad value '" + s + "'");
    }
  }
  std::string why;
  if (!o.isValid(&why)) throw IoError(file_name, 0, "invalid mono odometer options: " + why);
  return o;
}

MonoGroundOptions readMonoGroundOptions(const std::filesystem::path& yaml, MonoGroundOptions base) {
  std::ifstream in(yaml);
  if (!in) throw IoError(yaml.string(), 0, "cannot open file for reading");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseMonoGroundOptions(ss.str(), yaml.string(), base);
}

std::string monoGroundOptionsToYaml(const MonoGroundOptions& o) {
  std::ostringstream os;
  os << "# agrivo mono ground odometer options (docs/odometry_mono.md)\n";
  for (const Field& f : fields()) {
    std::string v;
    std::visit(
        [&](auto m) {
          using T = std::remove_cvref_t<decltype(o.*m)>;
          if constexpr (std::is_same_v<T, MonoGroundMethod>) v = toString(o.*m);
          else if constexpr (std::is_same_v<T, bool>) v = (o.*m) ? "true" : "false";
          else if constexpr (std::is_same_v<T, int>) v = std::to_string(o.*m);
          else v = num(o.*m);
        },
        f.member);
    os << f.key << ": " << v << "  # " << f.comment << "\n";
  }
  return os.str();
}

}  // namespace agrivo
