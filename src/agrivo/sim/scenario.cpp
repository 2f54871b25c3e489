// Scenarios: rigs, validation, scene construction and the named catalogue.

#include "agrivo/sim/scenario.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <sstream>
#include <utility>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/core/hash.h"
#include "agrivo/geometry/angles.h"

namespace agrivo::sim {

// ---- rigs ----

Rig monoRigSeed000() {
  RigCamera c;
  c.name = "cam0";
  c.camera = Camera::pinhole(640, 480, 535.0, 535.0, 319.5, 239.5);
  c.T_BS = cameraMountPose(0.2, 0.0, 0.9, deg2rad(20.0));
  return Rig{{c}};
}

Rig downStereoRigSeed001(double baseline_m) {
  if (!(baseline_m > 0.0) || !std::isfinite(baseline_m))
    throw InvalidArgument("stereo baseline must be positive, got " + std::to_string(baseline_m));
  RigCamera left, right;
  left.name = "cam0";
  right.name = "cam1";
  left.camera = right.camera = Camera::pinhole(640, 480, 574.0, 574.0, 319.5, 239.5);
  left.T_BS = cameraMountPose(0.0, +0.5 * baseline_m, 0.453, kPi / 2);
  right.T_BS = cameraMountPose(0.0, -0.5 * baseline_m, 0.453, kPi / 2);
  return Rig{{left, right}};
}

bool CalibrationError::isZero() const {
  return focal_rel == 0.0 && cx_px == 0.0 && cy_px == 0.0 && height_m == 0.0 && roll_rad == 0.0 &&
         pitch_rad == 0.0 && yaw_rad == 0.0 && baseline_rel == 0.0;
}

// ---- validation ----

namespace {

[[noreturn]] void bad(const std::string& what) { throw InvalidArgument("scenario: " + what); }

bool finite(double v) { return std::isfinite(v); }

}  // namespace

void Scenario::validate() const {
  if (rig.cameras.empty() || rig.cameras.size() > 2)
    bad("the rig needs 1 (mono) or 2 (stereo) cameras, has " + std::to_string(rig.cameras.size()));
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    std::string why;
    if (!rig.cameras[i].camera.isValid(&why)) bad("camera " + std::to_string(i) + ": " + why);
    const std::string& cam_name = rig.cameras[i].name;
    if (cam_name.empty()) bad("camera " + std::to_string(i) + " has no name");
    // The name is the camera's folder in the output: one plain path component.
    const bool plain = cam_name.size() <= 64 && cam_name != "." && cam_name != ".." &&
                       std::all_of(cam_name.begin(), cam_name.end(), [](char c) {
                         return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                                c == '_' || c == '-' || c == '.';
                       });
    if (!plain)
      bad("camera " + std::to_string(i) + " name '" + cam_name +
          "' is not a folder name (up to 64 letters, digits, '_', '-' and '.'; not '.' or '..')");
    if (!Renderer::frameFits(rig.cameras[i].camera, render.supersampling, &why))
      bad("camera " + std::to_string(i) + ": " + why);
  }
  // Time stamps are int64 ns from start_time_ns (the simulator checks that the last one fits).
  if (start_time_ns < 0) bad("start_time_ns must be >= 0, got " + std::to_string(start_time_ns));
  if (rig.stereo() && rig.cameras[0].name == rig.cameras[1].name)
    bad("the two cameras have the same name '" + rig.cameras[0].name + "'");
  {
    std::string why;
    if (!sensor.sensor.Check(&why)) bad("sensor: " + why);
    if (!render.Check(&why)) bad("render: " + why);
  }
  if (!(sensor.rate_hz > 0.0) || !finite(sensor.rate_hz)) bad("sensor.rate_hz must be positive");
  if (!(sensor.exposure_amplitude >= 0.0 && sensor.exposure_amplitude < 1.0))
    bad("sensor.exposure_amplitude must be in [0, 1)");
  if (!(sensor.exposure_period_s > 0.0)) bad("sensor.exposure_period_s must be positive");
  if (!(sensor.shutter_s >= 0.0) || !finite(sensor.shutter_s)) bad("sensor.shutter_s must be >= 0");
  if (sensor.blur_samples < 1 || sensor.blur_samples > 64)
    bad("sensor.blur_samples must be in [1, 64]");
  if (!(sensor.drop_probability >= 0.0 && sensor.drop_probability < 1.0))
    bad("sensor.drop_probability must be in [0, 1)");
  for (int k : sensor.dropped_frames)
    if (k < 0) bad("sensor.dropped_frames: negative frame index " + std::to_string(k));
  const auto& g = scene.ground;
  if (g.quarter_turns < 0 || g.quarter_turns > 3) bad("scene.ground.quarter_turns must be 0..3");
  if (!finite(g.offset_m.x()) || !finite(g.offset_m.y())) bad("scene.ground.offset_m not finite");
  if (!(g.photo_metres_per_pixel > 0.0))
    bad("scene.ground.photo_metres_per_pixel must be positive");
  {
    // Checked whatever the material: a box given is meant to be used.
    std::string why;
    if (!g.uneven_box.Check(&why)) bad("scene.ground.uneven_box: " + why);
  }
  const auto& a = scene.aisle;
  if (a.enabled) {
    if (!(a.width_m > 0.0)) bad("scene.aisle.width_m must be positive");
    if (!(a.bench_height_m > 0.0) || !(a.bench_depth_m > 0.0))
      bad("scene.aisle: bench height and depth must be positive");
    if (!(a.x_end_m > a.x_start_m)) bad("scene.aisle: x_end_m must exceed x_start_m");
  }
  const auto& vs = scene.vehicle_shadow;
  if (vs.enabled && (!(vs.length_m > 0.0) || !(vs.width_m > 0.0) || !(vs.height_m > 0.0)))
    bad("scene.vehicle_shadow: length, width and height must be positive");
  for (const auto& s : scene.moving_shadows)
    if (!(s.size_m.x() > 0.0) || !(s.size_m.y() > 0.0) || !(s.height_m > 0.0))
      bad("scene.moving_shadows: size and height must be positive");
  for (const auto& b : scene.moving_boxes)
    if (!(b.max_m.array() > b.min_m.array()).all())
      bad("scene.moving_boxes '" + b.name + "': max_m must exceed min_m in x, y and z");
  if (!(scene.max_range_m > 0.0)) bad("scene.max_range_m must be positive");
  if (path.empty()) bad("the path has no segments");
  VehiclePath::validate(path, perturbations);
  if (max_frames < 0) bad("max_frames must be >= 0");
  if (!(calibration_error.focal_rel > -0.5 && calibration_error.focal_rel < 0.5))
    bad("calibration_error.focal_rel must be in (-0.5, 0.5)");
  if (!(calibration_error.baseline_rel > -0.9 && calibration_error.baseline_rel < 0.9))
    bad("calibration_error.baseline_rel must be in (-0.9, 0.9)");
  // An error is a small offset of a real calibration: a principal point off by more than the
  // image, a height by more than a few metres or an angle by more than a half turn is a typo.
  const CalibrationError& ce = calibration_error;
  if (!(std::fabs(ce.cx_px) <= 1000.0) || !(std::fabs(ce.cy_px) <= 1000.0))
    bad("calibration_error.cx_px and cy_px must be within +-1000 px");
  if (!(std::fabs(ce.height_m) <= 10.0)) bad("calibration_error.height_m must be within +-10 m");
  for (const auto& [field, rad] : {std::pair<const char*, double>{"roll_deg", ce.roll_rad},
                                  {"pitch_deg", ce.pitch_rad}, {"yaw_deg", ce.yaw_rad}})
    if (!(std::fabs(rad) <= kPi)) bad(std::string("calibration_error.") + field + " must be within +-180 deg");
}

// ---- seeds ----

std::uint64_t subSeed(std::uint64_t seed, SeedUse use, std::uint64_t index) {
  std::uint64_t h = mix64(seed);
  h = mix64(h ^ static_cast<std::uint64_t>(use));
  h = mix64(h ^ index);
  return h ? h : 1;
}

// ---- transformed material ----

namespace {

/// m = Rz(k 90 deg) w + offset. Texel (i, j) of a world tile maps onto one texel of a material
/// tile of the same size: the values are permuted, so the box filter stays exact.
class TransformedMaterial final : public Material {
 public:
  TransformedMaterial(MaterialPtr base, int k, Eigen::Vector2d offset)
      : base_(std::move(base)), k_(k), offset_(offset) {}
  std::string name() const override { return base_->name(); }
  double finestTexel() const override { return base_->finestTexel(); }
  double minHeight() const override { return base_->minHeight(); }
  double maxHeight() const override { return base_->maxHeight(); }

  void fillTile(const TileRequest& req, float* albedo, float* height) const override {
    const int n = req.n;
    const double t = req.texel_m, x0 = req.x0, y0 = req.y0;
    TileRequest m = req;
    // Material coordinates of the world tile's corners for each quarter turn:
    // k=0 (x, y); k=1 (-y, x); k=2 (-x, -y); k=3 (y, -x).
    switch (k_) {
      case 0:
        m.x0 = x0;
        m.y0 = y0;
        break;
      case 1:
        m.x0 = -y0 - n * t;
        m.y0 = x0;
        break;
      case 2:
        m.x0 = -x0 - n * t;
        m.y0 = -y0 - n * t;
        break;
      default:
        m.x0 = y0;
        m.y0 = -x0 - n * t;
        break;
    }
    m.x0 += offset_.x();
    m.y0 += offset_.y();
    if (k_ == 0) {
      base_->fillTile(m, albedo, height);
      return;
    }
    std::vector<float> a(static_cast<std::size_t>(n) * n), h(a.size());
    base_->fillTile(m, a.data(), h.data());
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        int im, jm;  // material texel of world texel (i, j)
        switch (k_) {
          case 1:
            im = n - 1 - j;
            jm = i;
            break;
          case 2:
            im = n - 1 - i;
            jm = n - 1 - j;
            break;
          default:
            im = j;
            jm = n - 1 - i;
            break;
        }
        albedo[j * n + i] = a[static_cast<std::size_t>(jm) * n + im];
        height[j * n + i] = h[static_cast<std::size_t>(jm) * n + im];
      }
  }

 private:
  MaterialPtr base_;
  int k_;
  Eigen::Vector2d offset_;
};

}  // namespace

MaterialPtr makeTransformedMaterial(MaterialPtr base, int quarter_turns,
                                    const Eigen::Vector2d& offset_m) {
  if (quarter_turns < 0 || quarter_turns > 3) throw InvalidArgument("quarter_turns must be 0..3");
  if (quarter_turns == 0 && offset_m.isZero()) return base;
  return std::make_shared<TransformedMaterial>(std::move(base), quarter_turns, offset_m);
}

// ---- scene ----

MaterialPtr buildGroundMaterial(const Scenario& s, const cv::Mat& photo) {
  const GroundSpec& g = s.scene.ground;
  const std::uint64_t seed = subSeed(s.seed, SeedUse::kTexture);
  MaterialPtr m;
  if (g.material == "photo" || g.material == "photo_uneven") {
    if (photo.empty())
      throw InvalidArgument(
          "scenario '" + s.name + "': ground material \"photo\" needs a photo (" +
          (g.photo_path.empty() ? std::string("no photo path given") : g.photo_path) + ")");
    PhotoParams p;
    p.metres_per_pixel = g.photo_metres_per_pixel;
    p.height_per_albedo_m = g.photo_height_per_albedo_m;
    m = makePhotoMaterial(photo, p, seed);
    if (g.material == "photo_uneven")
      m = makeRelief(m, unevenBoxRelief(g.uneven_box, seed), seed, "photo_uneven");
  } else {
    MaterialSpec spec;
    spec.name = g.material;
    spec.seed = seed;
    spec.uneven_box = g.uneven_box;
    m = makeMaterial(spec);
  }
  return makeTransformedMaterial(m, g.quarter_turns, g.offset_m);
}

std::shared_ptr<Scene> buildScene(const Scenario& s, const cv::Mat& photo) {
  s.validate();
  auto scene = std::make_shared<Scene>();
  scene->ground = std::make_shared<Terrain>(buildGroundMaterial(s, photo));
  scene->light = s.scene.light;
  scene->max_range_m = s.scene.max_range_m;
  const AisleSpec& a = s.scene.aisle;
  if (a.enabled) {
    auto top =
        std::make_shared<Terrain>(makeMaterial(a.top_material, subSeed(s.seed, SeedUse::kObjects)));
    const double hw = 0.5 * a.width_m;
    BoxObject left, right;
    left.name = "bench_left";
    left.min_w = {a.x_start_m, hw, 0.0};
    left.max_w = {a.x_end_m, hw + a.bench_depth_m, a.bench_height_m};
    right.name = "bench_right";
    right.min_w = {a.x_start_m, -hw - a.bench_depth_m, 0.0};
    right.max_w = {a.x_end_m, -hw, a.bench_height_m};
    for (BoxObject* b : {&left, &right}) {
      b->texture = top;
      b->albedo = a.albedo;
      scene->boxes.push_back(*b);
    }
  }
  for (const MovingBoxSpec& mb : s.scene.moving_boxes) {
    BoxObject b;
    b.name = mb.name;
    b.min_w = mb.min_m;
    b.max_w = mb.max_m;
    b.velocity_w = mb.velocity_mps;
    b.t_ref_ns = 0;
    b.albedo = mb.albedo;
    scene->boxes.push_back(b);
  }
  const VehicleShadowSpec& v = s.scene.vehicle_shadow;
  if (v.enabled) {
    ShadowCaster c;
    c.frame = ShadowCaster::Frame::kBody;
    c.centre = {v.centre_x_m, v.centre_y_m};
    c.half_size = {0.5 * v.length_m, 0.5 * v.width_m};
    c.height_m = v.height_m;
    c.transmittance = v.transmittance;
    c.penumbra_m = v.penumbra_m;
    scene->shadows.push_back(c);
  }
  for (const MovingShadowSpec& ms : s.scene.moving_shadows) {
    ShadowCaster c;
    c.frame = ShadowCaster::Frame::kWorld;
    c.centre = ms.centre_m;
    c.half_size = 0.5 * ms.size_m;
    c.yaw = ms.yaw_rad;
    c.height_m = ms.height_m;
    c.velocity = ms.velocity_mps;
    c.t_ref_ns = 0;
    c.transmittance = ms.transmittance;
    c.penumbra_m = ms.penumbra_m;
    scene->shadows.push_back(c);
  }
  return scene;
}

// ---- named catalogue (data tables) ----

namespace {

constexpr double kTapeGrid = 0.1524;      // seed 000: 6 in tape grid and step of the straight tests
constexpr double kSeed000Speed = 0.11;    // m/s
constexpr double kSeed000SpinRate = 3.0;  // deg/s

struct Surface {
  const char* key;       // in the name
  const char* material;  // makeMaterial name
  const char* what;      // in the description
  int max_steps;         // listed distances: k * 0.1524 m for k = step..max_steps
  int step;
};
// Seed 000 section 5: 0.15-3.05 m on the tape floor; 1.524 m over the other floors.
constexpr Surface kSurfaces[] = {
    {"tape", "tape_floor", "the lab floor with tape marks on a 15.24 cm grid", 20, 1},
    {"concrete", "concrete", "low-contrast concrete", 10, 10},
    {"sand", "sand", "sand", 10, 10},
    {"gravel", "gravel", "gravel", 10, 10},
};

constexpr int kSpinAngles[] = {45, 90, 135, 180};

struct LatheTrack {
  const char* key;
  const char* material;
  const char* what;
};
// Seed 001 section III: the eight flower boxes.
constexpr LatheTrack kLatheTracks[] = {
    {"soil-flat", "soil", "soil, flat"},
    {"sugar-beet-flat", "sugar_beet", "sugar beet, flat"},
    {"sugar-beet-uneven", "sugar_beet_uneven", "sugar beet, uneven (holes up to ~96 mm)"},
    {"sugar-beet-grass-flat", "sugar_beet_grass", "sugar beet in grass, flat"},
    {"sugar-beet-grass-uneven", "sugar_beet_grass_uneven", "sugar beet in grass, uneven"},
    {"weeds-uneven", "weeds_uneven", "weeds, uneven"},
    {"sugar-beet-weeds-flat", "sugar_beet_weeds", "sugar beet with weeds, flat"},
    {"sugar-beet-weeds-uneven", "sugar_beet_weeds_uneven", "sugar beet with weeds, uneven"},
};

std::string metresText(double m) {
  std::ostringstream os;
  os.precision(2);
  os << std::fixed << m;
  return os.str();
}

Scenario seed000Base() {
  Scenario s;
  s.rig = monoRigSeed000();
  s.sensor.rate_hz = 10.0;
  s.sensor.sensor.vignetting = 0.25;
  s.perturbations.heading_wander_rad = deg2rad(0.15);  // slight steering wander
  s.perturbations.min_hz = 0.05;
  s.perturbations.max_hz = 0.5;
  return s;
}

// Seed 001's flower boxes seen by the downward rig: crop rows along the travel (world x), the
// camera over a row (material x = 0.25 m), the uneven box under the camera's path.
Scenario seed001Base(const std::string& material) {
  Scenario s;
  s.rig = downStereoRigSeed001(0.1);
  s.scene.ground.material = material;
  s.scene.ground.quarter_turns = 1;
  s.scene.ground.offset_m = {0.25, 0.0};
  s.scene.ground.uneven_box.x0 = 0.10;
  s.scene.ground.uneven_box.x1 = 0.40;
  s.scene.ground.uneven_box.y0 = -0.05;
  s.scene.ground.uneven_box.y1 = 0.75;
  s.scene.light.to_sun_w = {0.2, 0.3, 1.0};  // lamps above the lathe
  s.sensor.sensor.vignetting = 0.3;
  return s;
}

Scenario straight(const Surface& surf, double distance_m) {
  Scenario s = seed000Base();
  s.name = std::string("mono-straight-") + surf.key + "-" + metresText(distance_m) + "m";
  s.description =
      "seed 000: " + metresText(distance_m) + " m straight at 0.11 m/s, 10 Hz, over " + surf.what;
  s.scene.ground.material = surf.material;
  s.path = straightDrive(distance_m, kSeed000Speed);
  return s;
}

Scenario spin(int angle_deg) {
  Scenario s = seed000Base();
  s.name = "mono-spin-" + std::to_string(angle_deg);
  s.description = "seed 000: rotation on the spot by " + std::to_string(angle_deg) +
                  " deg clockwise at 3 deg/s, 10 Hz, over the tape floor";
  s.perturbations = {};
  s.path = spinInPlace(-deg2rad(angle_deg), deg2rad(kSeed000SpinRate));
  return s;
}

Scenario aisle() {
  Scenario s = seed000Base();
  s.name = "mono-aisle-3m";
  s.description =
      "seed 000: 3 m along a 0.53 m greenhouse aisle between 0.75 m benches of sugar beet, with "
      "the vehicle's own shadow";
  s.path = straightDrive(3.0, kSeed000Speed);
  s.scene.aisle.enabled = true;
  s.scene.vehicle_shadow.enabled = true;
  s.scene.light.to_sun_w = {-1.5, 0.3, 1.0};  // low sun behind: the shadow falls into view
  return s;
}

Scenario square() {
  Scenario s = seed000Base();
  s.name = "mono-square-1.5m";
  s.description =
      "seed 000: a 1.5 m square loop (left turns on the spot at 3 deg/s) with lens distortion and "
      "+-0.4 deg pitch/roll vibration";
  s.path = squareLoop(1.5, kSeed000Speed, deg2rad(kSeed000SpinRate));
  s.rig.cameras[0].camera.model = DistortionModel::kRadTan;
  s.rig.cameras[0].camera.distortion = {-0.12, 0.05, 4e-4, -3e-4};
  s.perturbations.roll_rad = deg2rad(0.4);
  s.perturbations.pitch_rad = deg2rad(0.4);
  s.perturbations.min_hz = 0.5;
  s.perturbations.max_hz = 3.0;
  return s;
}

Scenario lathe(const LatheTrack& t) {
  Scenario s = seed001Base(t.material);
  s.name = std::string("lathe-") + t.key;
  s.description =
      std::string("seed 001: lathe, 70 steps of 10 mm (700 mm) at 1 Hz, 71 stereo pairs, ") +
      t.what;
  s.sensor.rate_hz = 1.0;
  s.path = latheSteps(70, 0.01, 1.0);
  return s;
}

Scenario dynamic5hz() {
  Scenario s = seed001Base("sugar_beet_weeds_uneven");
  s.name = "stereo-dynamic-5hz";
  s.description =
      "seed 001: dynamic test, 700 mm at 0.1 m/s, 5 Hz, 4 ms shutter (motion blur), three "
      "missing frames, sugar beet with weeds, uneven";
  s.sensor.rate_hz = 5.0;
  s.sensor.shutter_s = 0.004;
  s.sensor.blur_samples = 5;
  s.sensor.dropped_frames = {9, 17, 26};
  s.path = straightDrive(0.7, 0.1);
  return s;
}

Scenario field5m() {
  Scenario s = seed001Base("sugar_beet");
  s.name = "stereo-field-5m";
  s.description =
      "seed 001 rig in a field: 5 m at 0.5 m/s, 30 Hz, gentle arcs, bumps of 1 deg roll/pitch "
      "and 8 mm height, soil with sugar-beet rows";
  s.scene.light = Light{};
  s.sensor.rate_hz = 30.0;
  s.sensor.shutter_s = 0.002;
  s.sensor.blur_samples = 3;
  s.sensor.exposure_amplitude = 0.05;
  s.sensor.exposure_period_s = 4.0;
  Segment a, b, c, d;
  a.kind = d.kind = Segment::Kind::kStraight;
  a.distance_m = d.distance_m = 1.0;
  a.speed_mps = b.speed_mps = c.speed_mps = d.speed_mps = 0.5;
  b.kind = c.kind = Segment::Kind::kArc;
  b.distance_m = c.distance_m = 1.5;
  b.radius_m = 6.0;
  c.radius_m = -6.0;
  s.path = {a, b, c, d};
  s.perturbations.heading_wander_rad = deg2rad(1.0);
  s.perturbations.roll_rad = deg2rad(1.0);
  s.perturbations.pitch_rad = deg2rad(1.0);
  s.perturbations.height_m = 0.008;
  s.perturbations.min_hz = 0.3;
  s.perturbations.max_hz = 2.0;
  return s;
}

struct Fixed {
  const char* name;
  Scenario (*make)();
};
constexpr Fixed kFixed[] = {
    {"mono-aisle-3m", aisle},
    {"mono-square-1.5m", square},
    {"stereo-dynamic-5hz", dynamic5hz},
    {"stereo-field-5m", field5m},
};

std::optional<double> parseNumber(std::string_view text) {
  double v = 0.0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v))
    return std::nullopt;
  return v;
}

std::optional<Scenario> tryNamed(const std::string& name) {
  for (const Fixed& f : kFixed)
    if (name == f.name) return f.make();
  for (const LatheTrack& t : kLatheTracks)
    if (name == std::string("lathe-") + t.key) return lathe(t);
  const std::string spin_prefix = "mono-spin-";
  if (name.starts_with(spin_prefix)) {
    const auto deg = parseNumber(std::string_view(name).substr(spin_prefix.size()));
    if (deg && *deg > 0.0 && *deg <= 3600.0 && *deg == std::floor(*deg))
      return spin(static_cast<int>(*deg));
    return std::nullopt;
  }
  const std::string straight_prefix = "mono-straight-";
  if (name.starts_with(straight_prefix) && name.ends_with("m")) {
    const std::string rest =
        name.substr(straight_prefix.size(), name.size() - straight_prefix.size() - 1);
    const auto dash = rest.find('-');
    if (dash == std::string::npos) return std::nullopt;
    const std::string key = rest.substr(0, dash);
    const auto metres = parseNumber(std::string_view(rest).substr(dash + 1));
    if (!metres || !(*metres > 0.0) || *metres > 1000.0) return std::nullopt;
    for (const Surface& surf : kSurfaces) {
      if (key != surf.key) continue;
      double d = *metres;
      const double k = std::round(d / kTapeGrid);
      if (k >= 1.0 && std::abs(d - k * kTapeGrid) <= 0.005) d = k * kTapeGrid;
      Scenario s = straight(surf, d);
      s.name = name;
      return s;
    }
  }
  return std::nullopt;
}

}  // namespace

std::vector<ScenarioInfo> scenarioNames() {
  std::vector<ScenarioInfo> out;
  for (const Surface& surf : kSurfaces)
    for (int k = surf.step; k <= surf.max_steps; k += surf.step) {
      const Scenario s = straight(surf, k * kTapeGrid);
      out.push_back({s.name, s.description});
    }
  for (int a : kSpinAngles) {
    const Scenario s = spin(a);
    out.push_back({s.name, s.description});
  }
  for (const Fixed& f : kFixed) {
    const Scenario s = f.make();
    out.push_back({s.name, s.description});
  }
  for (const LatheTrack& t : kLatheTracks) {
    const Scenario s = lathe(t);
    out.push_back({s.name, s.description});
  }
  std::stable_sort(out.begin(), out.end(), [](const ScenarioInfo& a, const ScenarioInfo& b) {
    return a.name.substr(0, a.name.find('-')) < b.name.substr(0, b.name.find('-'));
  });
  return out;
}

Scenario namedScenario(const std::string& name) {
  if (auto s = tryNamed(name)) return *s;
  throw InvalidArgument("unknown scenario '" + name +
                        "' (see 'agrivo simulate --list'; patterns: mono-straight-<tape|concrete|"
                        "sand|gravel>-<metres>m, mono-spin-<deg>)");
}

bool isNamedScenario(const std::string& name) { return tryNamed(name).has_value(); }

}  // namespace agrivo::sim
