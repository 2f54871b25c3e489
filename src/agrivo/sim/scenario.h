#pragma once
// Simulation scenarios: everything that defines a simulated sequence (the camera rig, the
// scene, the sensor, the calibration error of the written files, the vehicle's path and one
// seed), the rigs of the two seeds, a catalogue of named scenarios reproducing the seeds'
// experiments, and the construction of a renderable Scene from a scenario.
//
// Frames and units as in docs/conventions.md: the world is the body frame at the first frame,
// SI units inside (degrees only in files and flags). No file access here: a photo texture is
// handed over as a cv::Mat (io/scenario_io.h reads it).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/core/time.h"
#include "agrivo/geometry/se3.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/renderer.h"
#include "agrivo/sim/scene.h"
#include "agrivo/sim/sensor.h"
#include "agrivo/sim/vehicle_path.h"

namespace agrivo::sim {

// ---- rig ----

/// One camera of the rig and where it sits on the vehicle.
struct RigCamera {
  std::string name = "cam0";  ///< output folder / camera name (cam0 = left, cam1 = right)
  Camera camera;              ///< intrinsics, size and lens distortion used for rendering
  SE3d T_BS;                  ///< camera pose in the body frame: p_B = T_BS * p_S
};

/// 1 camera: mono; 2 cameras: stereo, cameras[0] = left (cam0), cameras[1] = right (cam1).
struct Rig {
  std::vector<RigCamera> cameras;
  bool stereo() const { return cameras.size() == 2; }
};

/// Seed 000's forward-looking mono camera: 640x480, fx = fy = 535 px, (cx, cy) = (319.5, 239.5),
/// 0.9 m above the ground, 0.2 m ahead of the turning centre, pitched 20 deg down, so that
/// row 380 sees the ground 1.5 m ahead of the turning centre.
Rig monoRigSeed000();
/// Seed 001's downward stereo rig: two 640x480 cameras, f = 574 px, 0.453 m above the
/// reference level (z = 0), looking straight down (image top towards +x_B), baseline across
/// the direction of travel: cam0 (left) at y = +b/2, cam1 (right) at y = -b/2.
Rig downStereoRigSeed001(double baseline_m = 0.1);

// ---- scene ----

/// The ground surface.
struct GroundSpec {
  std::string material = "tape_floor";     ///< makeMaterial() name (incl. "_uneven"), or "photo"
  std::string photo_path;                  ///< "photo": the image file (read by io, not by sim)
  double photo_metres_per_pixel = 5e-4;    ///< "photo": ground size of one photo pixel (m)
  double photo_height_per_albedo_m = 0.0;  ///< "photo": relief from brightness (m per albedo)
  /// World point w shows the material at m = Rz(quarter_turns x 90 deg) w + offset_m.
  /// 1 makes the materials' crop rows (along material y) and the uneven box (700 mm along
  /// material y) run along world x, the direction of travel. Exact: texels are permuted,
  /// not resampled.
  int quarter_turns = 0;
  Eigen::Vector2d offset_m{0.0, 0.0};  ///< material coordinates of the world origin (m)
  UnevenBoxParams uneven_box;          ///< relief of "_uneven" materials (material coordinates)
};

/// A greenhouse aisle: two benches (boxes) along world x, one each side of the path.
struct AisleSpec {
  bool enabled = false;                     ///< add the benches
  double width_m = 0.53;                    ///< free width between the benches (m), 0.46-0.61
  double bench_height_m = 0.75;             ///< height of the bench tops (m)
  double bench_depth_m = 1.0;               ///< depth of each bench across the aisle (m)
  double x_start_m = -1.0;                  ///< world x where the benches begin (m)
  double x_end_m = 6.0;                     ///< world x where they end (m)
  std::string top_material = "sugar_beet";  ///< material whose albedo textures the faces
  double albedo = 1.0;                      ///< scale of that albedo (-)
};

/// The vehicle's own shadow: a rectangle in the body frame at a height, moving with it.
struct VehicleShadowSpec {
  bool enabled = false;         ///< cast the shadow
  double length_m = 0.81;       ///< extent along body x (m) (seed 000's sprayer)
  double width_m = 0.41;        ///< extent along body y (m)
  double centre_x_m = 0.0;      ///< centre, body x (m)
  double centre_y_m = 0.0;      ///< centre, body y (m)
  double height_m = 0.6;        ///< height of the occluder above the ground (m)
  double transmittance = 0.25;  ///< sun light let through (0 black, 1 no shadow)
  double penumbra_m = 0.02;     ///< soft edge width on the ground (m)
};

/// A shadow patch moving over the ground (a cloud edge, a person): world-frame rectangle.
struct MovingShadowSpec {
  Eigen::Vector2d centre_m{1.0, 0.0};      ///< centre at the first frame, world (m)
  Eigen::Vector2d size_m{0.5, 0.5};        ///< extents along its x and y (m)
  double yaw_rad = 0.0;                    ///< rotation of the rectangle (rad)
  double height_m = 1.5;                   ///< height of the occluder (m)
  Eigen::Vector2d velocity_mps{0.0, 0.2};  ///< motion, world (m/s)
  double transmittance = 0.3;              ///< sun light let through (-)
  double penumbra_m = 0.05;                ///< soft edge width (m)
};

/// A box moving over the ground (an object passing through the view).
struct MovingBoxSpec {
  std::string name = "object";                  ///< for messages
  Eigen::Vector3d min_m{1.0, -0.1, 0.0};        ///< lower corner at the first frame, world (m)
  Eigen::Vector3d max_m{1.2, 0.1, 0.3};         ///< upper corner at the first frame, world (m)
  Eigen::Vector3d velocity_mps{0.0, 0.1, 0.0};  ///< motion, world (m/s)
  double albedo = 0.6;                          ///< albedo of its faces (-)
};

struct SceneSpec {
  GroundSpec ground;
  AisleSpec aisle;
  VehicleShadowSpec vehicle_shadow;
  std::vector<MovingShadowSpec> moving_shadows;
  std::vector<MovingBoxSpec> moving_boxes;
  Light light;
  double max_range_m = 40.0;  ///< rays longer than this see the sky (m)
};

// ---- sensor ----

struct SensorSpec {
  SensorOptions sensor;   ///< exposure, vignetting, noise, gamma
  double rate_hz = 10.0;  ///< frame rate (Hz); frame k at k / rate_hz
  /// Exposure changes: frame scale = 1 + amplitude sin(2 pi t / period) (t since the start).
  double exposure_amplitude = 0.0;  ///< relative amplitude (-), in [0, 1)
  double exposure_period_s = 10.0;  ///< period of the change (s), > 0
  /// Motion blur: the frame is the mean of blur_samples renders spread evenly over the
  /// shutter time centred on the frame's stamp. 0 or blur_samples = 1: none.
  double shutter_s = 0.0;           ///< exposure time (s), >= 0
  int blur_samples = 1;             ///< sub-poses averaged (-), >= 1
  std::vector<int> dropped_frames;  ///< frame indices missing from the written sequence
  double drop_probability = 0.0;    ///< chance that any other frame is dropped (seeded)
};

/// Error of the written calibration: sensor.yaml differs from the rendering camera by these.
struct CalibrationError {
  double focal_rel = 0.0;  ///< written fx, fy = (1 + focal_rel) x the true ones (-)
  double cx_px = 0.0;      ///< added to cx (px)
  double cy_px = 0.0;      ///< added to cy (px)
  double height_m = 0.0;   ///< added to the camera's height, T_BS z (m)
  /// Written R_BS = Rz(yaw) Ry(pitch) Rx(roll) R_BS_true: the camera rotated about its
  /// optical centre, in the body frame (pitch about body y, roll about x, yaw about z).
  double roll_rad = 0.0;   ///< (rad)
  double pitch_rad = 0.0;  ///< (rad)
  double yaw_rad = 0.0;    ///< (rad)
  /// Stereo: camera positions scaled about their midpoint by 1 + baseline_rel (-).
  double baseline_rel = 0.0;
  bool isZero() const;
};

// ---- scenario ----

struct Scenario {
  std::string name = "custom";  ///< catalogue name or file stem
  std::string description;      ///< one line
  Rig rig = monoRigSeed000();
  SceneSpec scene;
  SensorSpec sensor;
  CalibrationError calibration_error;
  std::vector<Segment> path = straightDrive(0.1524, 0.11);  ///< planar path segments
  Perturbations perturbations;  ///< wander and bumps; its seed is derived from `seed`
  RenderOptions render;         ///< threads is ignored for batch runs (1 per frame)
  /// One seed drives everything random (texture, perturbations, noise, drops): each draws a
  /// sub-seed derived from it (subSeed()).
  std::uint64_t seed = 1;
  TimeNs start_time_ns = 1'700'000'000'000'000'000;  ///< stamp of frame 0 (ns)
  int max_frames = 0;  ///< keep only the first max_frames nominal frames (0: all)

  /// Throws InvalidArgument naming the field when something is out of range.
  void validate() const;
};

/// What each random part of a scenario is seeded with.
enum class SeedUse : std::uint64_t {
  kTexture = 1,
  kPath = 2,
  kDrops = 3,
  kNoise = 4,
  kObjects = 5
};
/// A sub-seed of a scenario's seed (splitmix64 of seed, use and index).
std::uint64_t subSeed(std::uint64_t seed, SeedUse use, std::uint64_t index = 0);

/// A scene for rendering: ground, benches, shadows, light. photo is required when the ground
/// material is "photo" (8-bit gray or BGR). Throws InvalidArgument for an unknown material or a
/// missing photo.
std::shared_ptr<Scene> buildScene(const Scenario& scenario, const cv::Mat& photo = {});
/// The material of the ground (rotated and shifted as GroundSpec says).
MaterialPtr buildGroundMaterial(const Scenario& scenario, const cv::Mat& photo = {});
/// A material seen through a quarter-turn rotation and a shift: m = Rq w + offset.
MaterialPtr makeTransformedMaterial(MaterialPtr base, int quarter_turns,
                                    const Eigen::Vector2d& offset_m);

// ---- named catalogue ----

struct ScenarioInfo {
  std::string name;         ///< e.g. "mono-straight-tape-3.05m"
  std::string description;  ///< one line
};

/// Every named scenario (the patterns accept more, see namedScenario()).
std::vector<ScenarioInfo> scenarioNames();
/// The scenario of a name; also accepts "mono-straight-<surface>-<metres>m" for any distance
/// (surface: tape, concrete, sand, gravel; a distance within 5 mm of a multiple of 0.1524 m is
/// taken as that multiple) and "mono-spin-<deg>". Throws InvalidArgument for an unknown name.
Scenario namedScenario(const std::string& name);
/// True when namedScenario(name) would succeed.
bool isNamedScenario(const std::string& name);

}  // namespace agrivo::sim
