// Scenario YAML files: parsing with defaults, a base scenario and strict keys; writing back.

#include "agrivo/io/scenario_io.h"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/files.h"

namespace agrivo {
namespace fs = std::filesystem;
using namespace agrivo::sim;

namespace {

// ---- reading ----

class Parser {
 public:
  Parser(std::string file, fs::path base_dir)
      : file_(std::move(file)), base_dir_(std::move(base_dir)) {}

  static int lineOf(const YAML::Node& n) {
    const YAML::Mark m = n.Mark();
    return m.line >= 0 ? m.line + 1 : 0;
  }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& msg) const {
    throw IoError(file_, lineOf(at), msg);
  }

  /// Checks that n is a map whose keys are all in `allowed`.
  void checkMap(const YAML::Node& n, const std::string& where,
                std::initializer_list<const char*> allowed) const {
    if (!n.IsMap()) fail(n, where + ": expected a map of keys");
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string key = it->first.Scalar();
      bool known = false;
      for (const char* a : allowed) known = known || key == a;
      if (!known) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(it->first, "unknown key '" + key + "' in " + where + " (known: " + list + ")");
      }
    }
  }

  static YAML::Node child(const YAML::Node& map, const char* key) {
    const YAML::Node& m = map;
    return m[key];
  }

  double number(const YAML::Node& n, const std::string& key) const {
    double v = 0.0;
    bool ok = n.IsScalar();
    if (ok) {
      try {
        v = n.as<double>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
    }
    if (!ok) fail(n, "'" + key + "': expected a number");
    if (!std::isfinite(v)) fail(n, "'" + key + "': not a finite number");
    return v;
  }
  void get(const YAML::Node& map, const char* key, double& v, double scale = 1.0) const {
    if (YAML::Node n = child(map, key)) v = number(n, key) * scale;
  }
  void getDeg(const YAML::Node& map, const char* key, double& v_rad) const {
    get(map, key, v_rad, kPi / 180.0);
  }
  void get(const YAML::Node& map, const char* key, int& v) const {
    if (YAML::Node n = child(map, key)) {
      const double d = number(n, key);
      if (d != std::floor(d) || std::abs(d) > 2e9)
        fail(n, std::string("'") + key + "': expected an integer");
      v = static_cast<int>(d);
    }
  }
  void get(const YAML::Node& map, const char* key, bool& v) const {
    if (YAML::Node n = child(map, key)) {
      try {
        v = n.as<bool>();
      } catch (const YAML::Exception&) {
        fail(n, std::string("'") + key + "': expected true or false");
      }
    }
  }
  void get(const YAML::Node& map, const char* key, std::string& v) const {
    if (YAML::Node n = child(map, key)) {
      if (!n.IsScalar()) fail(n, std::string("'") + key + "': expected a text value");
      v = n.Scalar();
    }
  }
  template <typename Int>
  void getInteger(const YAML::Node& map, const char* key, Int& v) const {
    if (YAML::Node n = child(map, key)) {
      try {
        v = n.as<Int>();
      } catch (const YAML::Exception&) {
        fail(n, std::string("'") + key + "': expected an integer");
      }
    }
  }
  std::vector<double> numbers(const YAML::Node& n, const std::string& key,
                              std::size_t count = 0) const {
    if (!n.IsSequence()) fail(n, "'" + key + "': expected a list of numbers");
    if (count && n.size() != count)
      fail(n, "'" + key + "': expected " + std::to_string(count) + " numbers, got " +
                  std::to_string(n.size()));
    std::vector<double> out;
    for (std::size_t i = 0; i < n.size(); ++i) out.push_back(number(n[i], key));
    return out;
  }
  void get(const YAML::Node& map, const char* key, Eigen::Vector2d& v) const {
    if (YAML::Node n = child(map, key)) {
      const auto d = numbers(n, key, 2);
      v = {d[0], d[1]};
    }
  }
  void get(const YAML::Node& map, const char* key, Eigen::Vector3d& v) const {
    if (YAML::Node n = child(map, key)) {
      const auto d = numbers(n, key, 3);
      v = {d[0], d[1], d[2]};
    }
  }
  void get(const YAML::Node& map, const char* key, std::vector<int>& v) const {
    if (YAML::Node n = child(map, key)) {
      v.clear();
      for (double d : numbers(n, key)) {
        if (d != std::floor(d)) fail(n, std::string("'") + key + "': expected integers");
        v.push_back(static_cast<int>(d));
      }
    }
  }

  // ---- sections ----

  void camera(const YAML::Node& n, RigCamera& c, const std::string& where) const {
    checkMap(n, where,
             {"name", "resolution", "intrinsics", "distortion_model", "distortion_coefficients",
              "T_BS", "mount"});
    get(n, "name", c.name);
    if (YAML::Node r = child(n, "resolution")) {
      const auto d = numbers(r, "resolution", 2);
      c.camera.width = static_cast<int>(d[0]);
      c.camera.height = static_cast<int>(d[1]);
    }
    if (YAML::Node k = child(n, "intrinsics")) {
      const auto d = numbers(k, "intrinsics", 4);
      c.camera.fx = d[0];
      c.camera.fy = d[1];
      c.camera.cx = d[2];
      c.camera.cy = d[3];
    }
    if (YAML::Node m = child(n, "distortion_model")) {
      const auto model = distortionModelFromString(m.IsScalar() ? m.Scalar() : "");
      if (!model) fail(m, "'distortion_model': expected none, radtan or equidistant");
      c.camera.model = *model;
      if (*model == DistortionModel::kNone) c.camera.distortion.clear();
    }
    if (YAML::Node d = child(n, "distortion_coefficients"))
      c.camera.distortion = numbers(d, "distortion_coefficients");
    if (c.camera.model == DistortionModel::kNone && !c.camera.distortion.empty()) {
      bool zero = true;
      for (double v : c.camera.distortion) zero = zero && v == 0.0;
      if (!zero) fail(n, where + ": distortion coefficients given without a distortion_model");
      c.camera.distortion.clear();
    }
    std::string why;
    if (!c.camera.isValid(&why)) fail(n, where + ": " + why);
    if (child(n, "T_BS") && child(n, "mount")) fail(n, where + ": give T_BS or mount, not both");
    if (YAML::Node t = child(n, "T_BS")) {
      const auto d = numbers(t, "T_BS", 16);
      Eigen::Matrix4d M;
      for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = d[static_cast<std::size_t>(i)];
      const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
      if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
          R.determinant() < 0.0 || M.row(3).cwiseAbs().sum() != 1.0 || M(3, 3) != 1.0)
        fail(t, where + ": T_BS is not a rigid transform (row-major 4x4, last row 0 0 0 1)");
      c.T_BS = SE3d::fromMatrix(M);
    }
    if (YAML::Node m = child(n, "mount")) {
      checkMap(m, where + ".mount", {"x_m", "y_m", "z_m", "pitch_down_deg", "yaw_deg"});
      double x = 0, y = 0, z = 0, pitch = 0, yaw = 0;
      get(m, "x_m", x);
      get(m, "y_m", y);
      get(m, "z_m", z);
      getDeg(m, "pitch_down_deg", pitch);
      getDeg(m, "yaw_deg", yaw);
      c.T_BS = cameraMountPose(x, y, z, pitch, yaw);
    }
  }

  void rig(const YAML::Node& n, Rig& r) const {
    checkMap(n, "rig", {"preset", "baseline_m", "cameras"});
    std::string preset;
    get(n, "preset", preset);
    double baseline = 0.1;
    get(n, "baseline_m", baseline);
    if (!preset.empty()) {
      if (preset == "mono-seed000")
        r = monoRigSeed000();
      else if (preset == "stereo-seed001")
        r = downStereoRigSeed001(baseline);
      else
        fail(child(n, "preset"), "'preset': expected mono-seed000 or stereo-seed001");
    } else if (child(n, "baseline_m")) {
      fail(child(n, "baseline_m"), "'baseline_m' needs 'preset: stereo-seed001'");
    }
    if (YAML::Node cams = child(n, "cameras")) {
      if (!cams.IsSequence() || cams.size() < 1 || cams.size() > 2)
        fail(cams, "'rig.cameras': expected a list of 1 (mono) or 2 (stereo) cameras");
      std::vector<RigCamera> out;
      for (std::size_t i = 0; i < cams.size(); ++i) {
        RigCamera c = i < r.cameras.size() ? r.cameras[i] : monoRigSeed000().cameras[0];
        if (i >= r.cameras.size()) c.name = "cam" + std::to_string(i);
        camera(cams[i], c, "rig.cameras[" + std::to_string(i) + "]");
        out.push_back(c);
      }
      r.cameras = out;
    }
  }

  void ground(const YAML::Node& n, GroundSpec& g) const {
    checkMap(n, "scene.ground",
             {"material", "photo", "photo_metres_per_pixel", "photo_height_per_albedo_m",
              "quarter_turns", "offset_m", "uneven_box"});
    get(n, "material", g.material);
    if (YAML::Node p = child(n, "photo")) {
      get(n, "photo", g.photo_path);
      if (!g.photo_path.empty() && fs::path(g.photo_path).is_relative() && !base_dir_.empty())
        g.photo_path = (base_dir_ / g.photo_path).lexically_normal().string();
    }
    get(n, "photo_metres_per_pixel", g.photo_metres_per_pixel);
    get(n, "photo_height_per_albedo_m", g.photo_height_per_albedo_m);
    get(n, "quarter_turns", g.quarter_turns);
    get(n, "offset_m", g.offset_m);
    if (YAML::Node u = child(n, "uneven_box")) {
      checkMap(u, "scene.ground.uneven_box",
               {"x0_m", "y0_m", "x1_m", "y1_m", "holes", "peak_to_peak_m", "min_radius_m",
                "max_radius_m", "mound_fraction", "albedo_per_m"});
      UnevenBoxParams& b = g.uneven_box;
      get(u, "x0_m", b.x0);
      get(u, "y0_m", b.y0);
      get(u, "x1_m", b.x1);
      get(u, "y1_m", b.y1);
      get(u, "holes", b.holes);
      get(u, "peak_to_peak_m", b.peak_to_peak_m);
      get(u, "min_radius_m", b.min_radius_m);
      get(u, "max_radius_m", b.max_radius_m);
      get(u, "mound_fraction", b.mound_fraction);
      get(u, "albedo_per_m", b.albedo_per_m);
    }
    if (g.material != "photo" && g.material != "photo_uneven") {
      std::string base = g.material;
      if (base.ends_with("_uneven")) base.resize(base.size() - 7);
      bool known = false;
      for (const std::string& m : materialNames()) known = known || m == base;
      if (!known) {
        std::string list;
        for (const std::string& m : materialNames()) list += (list.empty() ? "" : ", ") + m;
        fail(child(n, "material") ? child(n, "material") : n,
             "unknown material '" + g.material + "' (known: " + list +
                 ", photo; suffix _uneven adds relief)");
      }
    }
  }

  void scene(const YAML::Node& n, SceneSpec& s) const {
    checkMap(n, "scene",
             {"ground", "aisle", "vehicle_shadow", "moving_shadows", "moving_boxes", "light",
              "max_range_m"});
    if (YAML::Node g = child(n, "ground")) ground(g, s.ground);
    if (YAML::Node a = child(n, "aisle")) {
      checkMap(a, "scene.aisle",
               {"enabled", "width_m", "bench_height_m", "bench_depth_m", "x_start_m", "x_end_m",
                "top_material", "albedo"});
      AisleSpec& x = s.aisle;
      x.enabled = true;  // giving the section turns it on unless it says otherwise
      get(a, "enabled", x.enabled);
      get(a, "width_m", x.width_m);
      get(a, "bench_height_m", x.bench_height_m);
      get(a, "bench_depth_m", x.bench_depth_m);
      get(a, "x_start_m", x.x_start_m);
      get(a, "x_end_m", x.x_end_m);
      get(a, "top_material", x.top_material);
      get(a, "albedo", x.albedo);
    }
    if (YAML::Node v = child(n, "vehicle_shadow")) {
      checkMap(v, "scene.vehicle_shadow",
               {"enabled", "length_m", "width_m", "centre_x_m", "centre_y_m", "height_m",
                "transmittance", "penumbra_m"});
      VehicleShadowSpec& x = s.vehicle_shadow;
      x.enabled = true;
      get(v, "enabled", x.enabled);
      get(v, "length_m", x.length_m);
      get(v, "width_m", x.width_m);
      get(v, "centre_x_m", x.centre_x_m);
      get(v, "centre_y_m", x.centre_y_m);
      get(v, "height_m", x.height_m);
      get(v, "transmittance", x.transmittance);
      get(v, "penumbra_m", x.penumbra_m);
    }
    if (YAML::Node list = child(n, "moving_shadows")) {
      if (!list.IsSequence()) fail(list, "'scene.moving_shadows': expected a list");
      s.moving_shadows.clear();
      for (std::size_t i = 0; i < list.size(); ++i) {
        const YAML::Node m = list[i];
        checkMap(m, "scene.moving_shadows[" + std::to_string(i) + "]",
                 {"centre_m", "size_m", "yaw_deg", "height_m", "velocity_mps", "transmittance",
                  "penumbra_m"});
        MovingShadowSpec x;
        get(m, "centre_m", x.centre_m);
        get(m, "size_m", x.size_m);
        getDeg(m, "yaw_deg", x.yaw_rad);
        get(m, "height_m", x.height_m);
        get(m, "velocity_mps", x.velocity_mps);
        get(m, "transmittance", x.transmittance);
        get(m, "penumbra_m", x.penumbra_m);
        s.moving_shadows.push_back(x);
      }
    }
    if (YAML::Node list = child(n, "moving_boxes")) {
      if (!list.IsSequence()) fail(list, "'scene.moving_boxes': expected a list");
      s.moving_boxes.clear();
      for (std::size_t i = 0; i < list.size(); ++i) {
        const YAML::Node m = list[i];
        checkMap(m, "scene.moving_boxes[" + std::to_string(i) + "]",
                 {"name", "min_m", "max_m", "velocity_mps", "albedo"});
        MovingBoxSpec x;
        get(m, "name", x.name);
        get(m, "min_m", x.min_m);
        get(m, "max_m", x.max_m);
        get(m, "velocity_mps", x.velocity_mps);
        get(m, "albedo", x.albedo);
        s.moving_boxes.push_back(x);
      }
    }
    if (YAML::Node l = child(n, "light")) {
      checkMap(l, "scene.light", {"to_sun", "sun", "ambient", "sky"});
      get(l, "to_sun", s.light.to_sun_w);
      if (s.light.to_sun_w.norm() == 0.0) fail(l, "'scene.light.to_sun' must not be zero");
      get(l, "sun", s.light.sun);
      get(l, "ambient", s.light.ambient);
      get(l, "sky", s.light.sky);
    }
    get(n, "max_range_m", s.max_range_m);
  }

  void sensor(const YAML::Node& n, SensorSpec& s) const {
    checkMap(n, "sensor",
             {"rate_hz", "exposure", "vignetting", "noise", "full_well_e", "read_noise_e", "gamma",
              "exposure_amplitude", "exposure_period_s", "shutter_s", "blur_samples",
              "dropped_frames", "drop_probability"});
    get(n, "rate_hz", s.rate_hz);
    get(n, "exposure", s.sensor.exposure);
    get(n, "vignetting", s.sensor.vignetting);
    get(n, "noise", s.sensor.noise);
    get(n, "full_well_e", s.sensor.full_well_e);
    get(n, "read_noise_e", s.sensor.read_noise_e);
    get(n, "gamma", s.sensor.gamma);
    get(n, "exposure_amplitude", s.exposure_amplitude);
    get(n, "exposure_period_s", s.exposure_period_s);
    get(n, "shutter_s", s.shutter_s);
    get(n, "blur_samples", s.blur_samples);
    get(n, "dropped_frames", s.dropped_frames);
    get(n, "drop_probability", s.drop_probability);
  }

  void calibrationError(const YAML::Node& n, CalibrationError& e) const {
    checkMap(n, "calibration_error",
             {"focal_rel", "cx_px", "cy_px", "height_m", "roll_deg", "pitch_deg", "yaw_deg",
              "baseline_rel"});
    get(n, "focal_rel", e.focal_rel);
    get(n, "cx_px", e.cx_px);
    get(n, "cy_px", e.cy_px);
    get(n, "height_m", e.height_m);
    getDeg(n, "roll_deg", e.roll_rad);
    getDeg(n, "pitch_deg", e.pitch_rad);
    getDeg(n, "yaw_deg", e.yaw_rad);
    get(n, "baseline_rel", e.baseline_rel);
  }

  void segment(const YAML::Node& n, Segment& s, const std::string& where) const {
    if (!n.IsMap()) fail(n, where + ": expected a map");
    const YAML::Node k = child(n, "kind");
    if (!k || !k.IsScalar())
      fail(n, where + ": missing 'kind' (straight, spin, arc, pause, steps)");
    const std::string kind = k.Scalar();
    if (kind == "straight") {
      checkMap(n, where, {"kind", "distance_m", "speed_mps"});
      s.kind = Segment::Kind::kStraight;
    } else if (kind == "spin") {
      checkMap(n, where, {"kind", "angle_deg", "rate_deg_s"});
      s.kind = Segment::Kind::kSpin;
    } else if (kind == "arc") {
      checkMap(n, where, {"kind", "distance_m", "speed_mps", "radius_m"});
      s.kind = Segment::Kind::kArc;
    } else if (kind == "pause") {
      checkMap(n, where, {"kind", "duration_s"});
      s.kind = Segment::Kind::kPause;
    } else if (kind == "steps") {
      checkMap(n, where, {"kind", "steps", "step_m", "step_period_s"});
      s.kind = Segment::Kind::kSteps;
    } else {
      fail(k, where + ": unknown kind '" + kind + "' (straight, spin, arc, pause, steps)");
    }
    get(n, "distance_m", s.distance_m);
    get(n, "speed_mps", s.speed_mps);
    getDeg(n, "angle_deg", s.angle_rad);
    getDeg(n, "rate_deg_s", s.rate_radps);
    get(n, "radius_m", s.radius_m);
    get(n, "duration_s", s.duration_s);
    get(n, "steps", s.steps);
    get(n, "step_m", s.step_m);
    get(n, "step_period_s", s.step_period_s);
  }

  void path(const YAML::Node& n, Scenario& sc) const {
    checkMap(n, "path", {"segments", "perturbations"});
    if (YAML::Node segs = child(n, "segments")) {
      if (!segs.IsSequence() || segs.size() == 0)
        fail(segs, "'path.segments': expected a non-empty list");
      sc.path.clear();
      for (std::size_t i = 0; i < segs.size(); ++i) {
        Segment s;
        segment(segs[i], s, "path.segments[" + std::to_string(i) + "]");
        sc.path.push_back(s);
      }
    }
    if (YAML::Node p = child(n, "perturbations")) {
      checkMap(p, "path.perturbations",
               {"heading_wander_deg", "roll_deg", "pitch_deg", "height_m", "min_hz", "max_hz",
                "components"});
      Perturbations& x = sc.perturbations;
      getDeg(p, "heading_wander_deg", x.heading_wander_rad);
      getDeg(p, "roll_deg", x.roll_rad);
      getDeg(p, "pitch_deg", x.pitch_rad);
      get(p, "height_m", x.height_m);
      get(p, "min_hz", x.min_hz);
      get(p, "max_hz", x.max_hz);
      get(p, "components", x.components);
    }
  }

  void render(const YAML::Node& n, RenderOptions& r) const {
    if (n.IsMap())
      for (const char* gone : {"march_step_texels", "march_step_pixels", "refine_iterations"})
        if (n[gone])
          fail(n[gone], std::string("'") + gone +
                            "' is no longer used: the height-field march looks at every cell a ray "
                            "crosses (remove the key)");
    checkMap(n, "render", {"supersampling", "threads"});
    get(n, "supersampling", r.supersampling);
    get(n, "threads", r.threads);
  }

  Scenario scenario(const YAML::Node& root, const std::string& default_name) const {
    if (!root.IsMap()) throw IoError(file_, 0, "expected a YAML map of scenario keys");
    checkMap(root, "the scenario",
             {"base", "name", "description", "seed", "start_time_ns", "max_frames", "rig", "scene",
              "sensor", "calibration_error", "path", "render"});
    Scenario s;
    s.name = default_name;
    if (YAML::Node b = child(root, "base")) {
      if (!b.IsScalar()) fail(b, "'base': expected a scenario name");
      if (!isNamedScenario(b.Scalar()))
        fail(b, "'base': unknown scenario '" + b.Scalar() + "' (see agrivo simulate --list)");
      s = namedScenario(b.Scalar());
    }
    get(root, "name", s.name);
    get(root, "description", s.description);
    getInteger(root, "seed", s.seed);
    getInteger(root, "start_time_ns", s.start_time_ns);
    get(root, "max_frames", s.max_frames);
    if (YAML::Node n = child(root, "rig")) rig(n, s.rig);
    if (YAML::Node n = child(root, "scene")) scene(n, s.scene);
    if (YAML::Node n = child(root, "sensor")) sensor(n, s.sensor);
    if (YAML::Node n = child(root, "calibration_error")) calibrationError(n, s.calibration_error);
    if (YAML::Node n = child(root, "path")) path(n, s);
    if (YAML::Node n = child(root, "render")) render(n, s.render);
    try {
      s.validate();
    } catch (const InvalidArgument& e) {
      throw IoError(file_, 0, e.what());
    }
    return s;
  }

 private:
  std::string file_;
  fs::path base_dir_;
};

// ---- writing ----

std::string num(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
std::string deg(double rad) { return num(rad2deg(rad)); }
std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}
std::string vec(const Eigen::Vector2d& v) { return list({v.x(), v.y()}); }
std::string vec(const Eigen::Vector3d& v) { return list({v.x(), v.y(), v.z()}); }
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}
const char* boolean(bool b) { return b ? "true" : "false"; }

}  // namespace

Scenario parseScenarioYaml(const std::string& text, const std::string& file_name,
                           const fs::path& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw IoError(file_name, e.mark.line >= 0 ? e.mark.line + 1 : 0, "malformed YAML: " + e.msg);
  }
  std::string stem = fs::path(file_name).stem().string();
  if (stem.empty() || stem == "<scenario>" || stem == "scenario") stem = "custom";
  return Parser(file_name, base_dir).scenario(root, stem);
}

Scenario readScenarioYaml(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path.string(), 0, "file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string(), 0, "cannot open file for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parseScenarioYaml(ss.str(), path.string(), fs::absolute(path, ec).parent_path());
}

std::string scenarioToYaml(const Scenario& s) {
  std::ostringstream o;
  o << "# agrivo simulation scenario (docs/simulator.md). Degrees in *_deg keys, SI elsewhere.\n"
    << "name: " << quoted(s.name) << "\n"
    << "description: " << quoted(s.description) << "\n"
    << "seed: " << s.seed << "\n"
    << "start_time_ns: " << s.start_time_ns << "\n"
    << "max_frames: " << s.max_frames << "\n";
  o << "rig:\n  cameras:\n";
  for (const RigCamera& c : s.rig.cameras) {
    const Camera& k = c.camera;
    o << "    - name: " << quoted(c.name) << "\n"
      << "      resolution: [" << k.width << ", " << k.height << "]\n"
      << "      intrinsics: " << list({k.fx, k.fy, k.cx, k.cy}) << "  # fx, fy, cx, cy (px)\n"
      << "      distortion_model: " << toString(k.model) << "\n"
      << "      distortion_coefficients: " << list(k.distortion) << "\n";
    std::vector<double> t;
    const Eigen::Matrix4d M = c.T_BS.matrix();
    for (int i = 0; i < 16; ++i) t.push_back(M(i / 4, i % 4));
    o << "      T_BS: " << list(t) << "  # row-major 4x4, camera pose in the body frame\n";
  }
  const GroundSpec& g = s.scene.ground;
  const UnevenBoxParams& u = g.uneven_box;
  o << "scene:\n  ground:\n"
    << "    material: " << quoted(g.material) << "\n"
    << "    photo: " << quoted(g.photo_path) << "\n"
    << "    photo_metres_per_pixel: " << num(g.photo_metres_per_pixel) << "\n"
    << "    photo_height_per_albedo_m: " << num(g.photo_height_per_albedo_m) << "\n"
    << "    quarter_turns: " << g.quarter_turns << "\n"
    << "    offset_m: " << vec(g.offset_m) << "\n"
    << "    uneven_box: {x0_m: " << num(u.x0) << ", y0_m: " << num(u.y0) << ", x1_m: " << num(u.x1)
    << ", y1_m: " << num(u.y1) << ", holes: " << u.holes
    << ", peak_to_peak_m: " << num(u.peak_to_peak_m) << ", min_radius_m: " << num(u.min_radius_m)
    << ", max_radius_m: " << num(u.max_radius_m) << ", mound_fraction: " << num(u.mound_fraction)
    << ", albedo_per_m: " << num(u.albedo_per_m) << "}\n";
  const AisleSpec& a = s.scene.aisle;
  o << "  aisle: {enabled: " << boolean(a.enabled) << ", width_m: " << num(a.width_m)
    << ", bench_height_m: " << num(a.bench_height_m) << ", bench_depth_m: " << num(a.bench_depth_m)
    << ", x_start_m: " << num(a.x_start_m) << ", x_end_m: " << num(a.x_end_m)
    << ", top_material: " << quoted(a.top_material) << ", albedo: " << num(a.albedo) << "}\n";
  const VehicleShadowSpec& v = s.scene.vehicle_shadow;
  o << "  vehicle_shadow: {enabled: " << boolean(v.enabled) << ", length_m: " << num(v.length_m)
    << ", width_m: " << num(v.width_m) << ", centre_x_m: " << num(v.centre_x_m)
    << ", centre_y_m: " << num(v.centre_y_m) << ", height_m: " << num(v.height_m)
    << ", transmittance: " << num(v.transmittance) << ", penumbra_m: " << num(v.penumbra_m)
    << "}\n";
  o << "  moving_shadows:" << (s.scene.moving_shadows.empty() ? " []" : "") << "\n";
  for (const MovingShadowSpec& m : s.scene.moving_shadows)
    o << "    - {centre_m: " << vec(m.centre_m) << ", size_m: " << vec(m.size_m)
      << ", yaw_deg: " << deg(m.yaw_rad) << ", height_m: " << num(m.height_m)
      << ", velocity_mps: " << vec(m.velocity_mps) << ", transmittance: " << num(m.transmittance)
      << ", penumbra_m: " << num(m.penumbra_m) << "}\n";
  o << "  moving_boxes:" << (s.scene.moving_boxes.empty() ? " []" : "") << "\n";
  for (const MovingBoxSpec& m : s.scene.moving_boxes)
    o << "    - {name: " << quoted(m.name) << ", min_m: " << vec(m.min_m)
      << ", max_m: " << vec(m.max_m) << ", velocity_mps: " << vec(m.velocity_mps)
      << ", albedo: " << num(m.albedo) << "}\n";
  const Light& l = s.scene.light;
  o << "  light: {to_sun: " << vec(l.to_sun_w) << ", sun: " << num(l.sun)
    << ", ambient: " << num(l.ambient) << ", sky: " << num(l.sky) << "}\n"
    << "  max_range_m: " << num(s.scene.max_range_m) << "\n";
  const SensorSpec& se = s.sensor;
  o << "sensor:\n"
    << "  rate_hz: " << num(se.rate_hz) << "\n"
    << "  exposure: " << num(se.sensor.exposure) << "\n"
    << "  vignetting: " << num(se.sensor.vignetting) << "\n"
    << "  noise: " << boolean(se.sensor.noise) << "\n"
    << "  full_well_e: " << num(se.sensor.full_well_e) << "\n"
    << "  read_noise_e: " << num(se.sensor.read_noise_e) << "\n"
    << "  gamma: " << num(se.sensor.gamma) << "\n"
    << "  exposure_amplitude: " << num(se.exposure_amplitude) << "\n"
    << "  exposure_period_s: " << num(se.exposure_period_s) << "\n"
    << "  shutter_s: " << num(se.shutter_s) << "\n"
    << "  blur_samples: " << se.blur_samples << "\n"
    << "  dropped_frames: [";
  for (std::size_t i = 0; i < se.dropped_frames.size(); ++i)
    o << (i ? ", " : "") << se.dropped_frames[i];
  o << "]\n  drop_probability: " << num(se.drop_probability) << "\n";
  const CalibrationError& e = s.calibration_error;
  o << "calibration_error: {focal_rel: " << num(e.focal_rel) << ", cx_px: " << num(e.cx_px)
    << ", cy_px: " << num(e.cy_px) << ", height_m: " << num(e.height_m)
    << ", roll_deg: " << deg(e.roll_rad) << ", pitch_deg: " << deg(e.pitch_rad)
    << ", yaw_deg: " << deg(e.yaw_rad) << ", baseline_rel: " << num(e.baseline_rel) << "}\n";
  o << "path:\n  segments:\n";
  for (const Segment& g2 : s.path) {
    switch (g2.kind) {
      case Segment::Kind::kStraight:
        o << "    - {kind: straight, distance_m: " << num(g2.distance_m)
          << ", speed_mps: " << num(g2.speed_mps) << "}\n";
        break;
      case Segment::Kind::kSpin:
        o << "    - {kind: spin, angle_deg: " << deg(g2.angle_rad)
          << ", rate_deg_s: " << deg(g2.rate_radps) << "}\n";
        break;
      case Segment::Kind::kArc:
        o << "    - {kind: arc, distance_m: " << num(g2.distance_m)
          << ", speed_mps: " << num(g2.speed_mps) << ", radius_m: " << num(g2.radius_m) << "}\n";
        break;
      case Segment::Kind::kPause:
        o << "    - {kind: pause, duration_s: " << num(g2.duration_s) << "}\n";
        break;
      case Segment::Kind::kSteps:
        o << "    - {kind: steps, steps: " << g2.steps << ", step_m: " << num(g2.step_m)
          << ", step_period_s: " << num(g2.step_period_s) << "}\n";
        break;
    }
  }
  const Perturbations& p = s.perturbations;
  o << "  perturbations: {heading_wander_deg: " << deg(p.heading_wander_rad)
    << ", roll_deg: " << deg(p.roll_rad) << ", pitch_deg: " << deg(p.pitch_rad)
    << ", height_m: " << num(p.height_m) << ", min_hz: " << num(p.min_hz)
    << ", max_hz: " << num(p.max_hz) << ", components: " << p.components << "}\n";
  const RenderOptions& r = s.render;
  o << "render: {supersampling: " << r.supersampling << ", threads: " << r.threads << "}\n";
  return o.str();
}

void writeScenarioYaml(const fs::path& path, const Scenario& scenario) {
  const std::string text = scenarioToYaml(scenario);
  std::ofstream out = openForWriting(path, std::ios::binary);
  out << text;
  out.flush();
  if (!out) throw IoError(path.string(), 0, "write failed (disk full?)");
}

Scenario loadScenario(const std::string& name_or_file) {
  const fs::path p(name_or_file);
  const std::string ext = p.extension().string();
  std::error_code ec;
  if (ext == ".yaml" || ext == ".yml" || fs::is_regular_file(p, ec)) return readScenarioYaml(p);
  return namedScenario(name_or_file);
}

cv::Mat loadScenarioPhoto(const Scenario& s) {
  const GroundSpec& g = s.scene.ground;
  if (g.material != "photo" && g.material != "photo_uneven") return {};
  if (g.photo_path.empty())
    throw IoError("", 0, "scenario '" + s.name + "': ground material photo needs 'photo: FILE'");
  std::error_code ec;
  if (!fs::exists(g.photo_path, ec)) throw IoError(g.photo_path, 0, "photo texture not found");
  cv::Mat img = cv::imread(g.photo_path, cv::IMREAD_ANYCOLOR);
  if (img.empty()) throw IoError(g.photo_path, 0, "cannot decode the photo texture");
  if (img.depth() != CV_8U) throw IoError(g.photo_path, 0, "photo texture must be 8-bit");
  return img;
}

}  // namespace agrivo
