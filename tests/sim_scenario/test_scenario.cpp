// Scenarios, the sequence simulator, the ASL writer, scenario files and `agrivo simulate`.
// The ground-truth checks use only what was written to disk (calibration, ground truth, PNG).

#include <gtest/gtest.h>

#include <functional>

#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <set>
#include <sstream>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/camera/undistort.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/asl_writer.h"
#include "agrivo/io/calibration_io.h"
#include "agrivo/io/scenario_io.h"
#include "agrivo/io/sequence.h"
#include "agrivo/io/trajectory_io.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"
#include "ecc_shift.h"
#include "test_paths.h"
#ifdef AGRIVO_CLI_PATH
#include "cli/cli_runner.h"
#endif

namespace agrivo::sim::test {
namespace {
namespace fs = std::filesystem;
using agrivo::test::scratchDir;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

using agrivo::test::shiftBetween;  // ecc_shift.h

cv::Mat undistort(const cv::Mat& img, const Camera& cam) {
  if (cam.model == DistortionModel::kNone) return img;
  const UndistortMaps maps = computeUndistortMaps(cam);
  cv::Mat out;
  cv::remap(img, out, maps.map_x, maps.map_y, cv::INTER_CUBIC, cv::BORDER_CONSTANT);
  return out;
}

// Residual (px) of a pixel homography G that maps a's (undistorted) pixels to b's, measured in
// a's roi: b is warped into a's frame, warped(p) = b(G' p), and ECC finds the shift s that
// aligns a(roi) with it. G' = T(-f) G, with f the fractional part of G at the roi's centre, so
// that the warp samples b at whole pixels there: for a pure translation (the downward camera)
// the warp is exact, and the interpolation bias of a constant sub-pixel phase never enters.
// G's error at the centre is then J s - f (J = dG'/dp). Both images are smoothed first
// (sigma 1 px, the same on both) so that ECC's own interpolation is accurate.
double homographyResidual(const cv::Mat& a8, const cv::Mat& b8, const Eigen::Matrix3d& G,
                          const cv::Rect& roi) {
  cv::Mat a, b;
  a8.convertTo(a, CV_32F);
  b8.convertTo(b, CV_32F);
  cv::GaussianBlur(a, a, cv::Size(), 1.0);
  cv::GaussianBlur(b, b, cv::Size(), 1.0);
  const Eigen::Vector2d c(roi.x + 0.5 * (roi.width - 1), roi.y + 0.5 * (roi.height - 1));
  const Eigen::Vector2d gc = *applyHomography(G, c);
  const Eigen::Vector2d f(gc.x() - std::round(gc.x()), gc.y() - std::round(gc.y()));
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 2) = -f.x();
  T(1, 2) = -f.y();
  const Eigen::Matrix3d Gp = normalizeHomography(T * G);
  Eigen::Matrix2d J;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector2d d = Eigen::Vector2d::Unit(k);
    J.col(k) = (*applyHomography(Gp, c + d) - *applyHomography(Gp, c - d)) / 2.0;
  }
  cv::Mat Hcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) Hcv.at<double>(r, col) = Gp(r, col);
  cv::Mat warped;
  cv::warpPerspective(b, warped, Hcv, b.size(), cv::INTER_CUBIC | cv::WARP_INVERSE_MAP);
  const cv::Point2d tl(roi.x, roi.y);
  const cv::Point2d s = shiftBetween(a(roi), warped, tl) - tl;
  return (J * Eigen::Vector2d(s.x, s.y) - f).norm();
}

/// A small camera (160x120) with the seed-000 mount, for the cheap tests.
Rig smallMonoRig() {
  Rig r = monoRigSeed000();
  r.cameras[0].camera = r.cameras[0].camera.scaled(160, 120);
  return r;
}

Scenario smallScenario(std::uint64_t seed = 3) {
  Scenario s;
  s.name = "small";
  s.rig = smallMonoRig();
  s.scene.ground.material = "gravel";
  s.path = straightDrive(0.1, 0.11);
  s.render.supersampling = 1;
  s.seed = seed;
  s.max_frames = 2;
  return s;
}

struct ReadBack {
  SequenceInfo info;
  std::vector<Frame> frames;
  Trajectory gt;
};

ReadBack readBack(const fs::path& dir) {
  ReadBack r;
  auto seq = openSequence(dir);
  r.info = seq->info();
  while (auto f = seq->next()) r.frames.push_back(*f);
  r.gt = readTrajectory(dir / "state_groundtruth_estimate0" / "data.csv").trajectory;
  return r;
}

const SE3d* gtAt(const Trajectory& gt, TimeNs t) {
  for (const auto& p : gt.poses)
    if (p.t_ns == t) return &p.T_w_b;
  return nullptr;
}

}  // namespace

// ---- rigs and catalogue ----

TEST(Rigs, MonoRow380SeesTheGround1p5mAheadOfTheTurningCentre) {
  const Rig rig = monoRigSeed000();
  ASSERT_EQ(rig.cameras.size(), 1u);
  const auto uv = groundToPixel(rig.cameras[0].camera, rig.cameras[0].T_BS, {1.5, 0.0, 0.0});
  ASSERT_TRUE(uv);
  EXPECT_NEAR(uv->y(), 380.0, 0.5);
  EXPECT_NEAR(uv->x(), 319.5, 1e-9);
  EXPECT_NEAR(rig.cameras[0].T_BS.translation().z(), 0.9, 1e-12);
}

TEST(Rigs, DownwardStereoHasTheLeftCameraAtPlusY) {
  const Rig rig = downStereoRigSeed001(0.08);
  ASSERT_TRUE(rig.stereo());
  EXPECT_EQ(rig.cameras[0].name, "cam0");
  EXPECT_NEAR(rig.cameras[0].T_BS.translation().y(), 0.04, 1e-12);
  EXPECT_NEAR(rig.cameras[1].T_BS.translation().y(), -0.04, 1e-12);
  for (const RigCamera& c : rig.cameras) {
    EXPECT_NEAR(c.T_BS.translation().z(), 0.453, 1e-12);
    EXPECT_NEAR((c.T_BS.rotation() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, 0, -1)).norm(),
                0.0, 1e-12);
    EXPECT_DOUBLE_EQ(c.camera.fx, 574.0);
  }
  // A ground point at y = 0 appears right of the centre in the left image (x_S = -y_B).
  const auto uv = groundToPixel(rig.cameras[0].camera, rig.cameras[0].T_BS, {0.0, 0.0, 0.0});
  ASSERT_TRUE(uv);
  EXPECT_GT(uv->x(), 319.5);
  EXPECT_THROW(downStereoRigSeed001(0.0), InvalidArgument);
}

TEST(Catalogue, EveryNameResolvesWithADescription) {
  const auto names = scenarioNames();
  std::set<std::string> seen;
  for (const auto& n : names) {
    EXPECT_TRUE(seen.insert(n.name).second) << "duplicate " << n.name;
    EXPECT_FALSE(n.description.empty()) << n.name;
    const Scenario s = namedScenario(n.name);
    EXPECT_EQ(s.name, n.name);
    EXPECT_NO_THROW(s.validate()) << n.name;
  }
  for (const char* must :
       {"mono-straight-tape-0.15m", "mono-straight-tape-3.05m", "mono-straight-concrete-1.52m",
        "mono-straight-sand-1.52m", "mono-straight-gravel-1.52m", "mono-spin-45", "mono-spin-180",
        "mono-aisle-3m", "mono-square-1.5m", "lathe-soil-flat", "lathe-sugar-beet-weeds-uneven",
        "lathe-weeds-uneven", "stereo-dynamic-5hz", "stereo-field-5m"})
    EXPECT_TRUE(seen.count(must)) << must;
  EXPECT_EQ(std::count_if(names.begin(), names.end(),
                          [](const auto& n) { return n.name.starts_with("lathe-"); }),
            8);
}

// What would write outside the output folder, overflow the time stamps or exhaust memory is
// refused before anything is rendered, with a message that says what is wrong.
// Why validate() refuses a scenario ("" when it does not).
std::string refusal(const Scenario& s) {
  try {
    s.validate();
  } catch (const InvalidArgument& e) {
    return std::string(e.what());
  }
  return std::string();
}

TEST(Catalogue, NamesTimesAndSizesThatCannotBeWrittenAreRefused) {
  const Scenario good = namedScenario("mono-straight-tape-0.15m");
  ASSERT_NO_THROW(good.validate());
  for (const std::string& name :
       std::vector<std::string>{"../evil", "a/b", "/abs", ".", "..", "cam 0", "cam\\0", std::string(65, 'a')}) {
    Scenario s = good;
    s.rig.cameras[0].name = name;
    EXPECT_NE(refusal(s).find("is not a folder name"), std::string::npos) << "'" << name << "': " << refusal(s);
  }
  for (const std::string& name : std::vector<std::string>{"cam0", "left-cam_1.v2", std::string(64, 'a')}) {
    Scenario s = good;
    s.rig.cameras[0].name = name;
    EXPECT_EQ(refusal(s), "") << name;
  }
  Scenario early = good;
  early.start_time_ns = -1;
  EXPECT_NE(refusal(early).find("start_time_ns must be >= 0"), std::string::npos) << refusal(early);
  // A start that leaves no room for the path's 1.4 s: valid by itself, refused by the simulator.
  Scenario late = good;
  late.start_time_ns = std::numeric_limits<TimeNs>::max() - 1'000'000'000;
  EXPECT_EQ(refusal(late), "");
  try {
    SequenceSimulator sim(late);
    ADD_FAILURE() << "no error for a start time at the end of int64";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("overflows"), std::string::npos) << e.what();
  }
  late.start_time_ns = std::numeric_limits<TimeNs>::max() - 4'000'000'000;
  EXPECT_NO_THROW(SequenceSimulator{late});
  // 8192 x 8192 at 2x2: 268M sub-samples, more than a renderer takes (2^26); refused before
  // anything is allocated, by the scenario and by the Renderer itself.
  Scenario huge = good;
  huge.rig.cameras[0].camera.width = huge.rig.cameras[0].camera.height = 8192;
  huge.rig.cameras[0].camera.cx = huge.rig.cameras[0].camera.cy = 4095.5;
  EXPECT_NE(refusal(huge).find("8192x8192 px at 2x2 super-sampling is 268435456 sub-samples a frame, more than"), std::string::npos)
      << refusal(huge);
  EXPECT_THROW(Renderer(buildScene(good), huge.rig.cameras[0].camera, huge.rig.cameras[0].T_BS, huge.render),
               InvalidArgument);
  huge.render.supersampling = 1;  // 67.1M: just at the limit
  EXPECT_EQ(refusal(huge), "");
}

// A calibration error is a small offset of a real calibration: a typo such as 1e9 degrees is
// refused, naming the field; the largest sensible offsets are taken.
TEST(Catalogue, CalibrationErrorsBeyondAnyRealOneAreRefused) {
  const Scenario good = namedScenario("mono-straight-tape-0.15m");
  struct Case {
    double CalibrationError::*field;
    double bad, ok;
    const char* message;
  };
  for (const Case& c : std::vector<Case>{{&CalibrationError::roll_rad, deg2rad(1e9), deg2rad(-180.0), "roll_deg"},
                                         {&CalibrationError::pitch_rad, deg2rad(181.0), deg2rad(90.0), "pitch_deg"},
                                         {&CalibrationError::yaw_rad, std::nan(""), deg2rad(180.0), "yaw_deg"},
                                         {&CalibrationError::height_m, 11.0, -10.0, "height_m"},
                                         {&CalibrationError::cx_px, 1e300, 1000.0, "cx_px"},
                                         {&CalibrationError::cy_px, -1001.0, -1000.0, "cy_px"}}) {
    Scenario s = good;
    s.calibration_error.*c.field = c.bad;
    EXPECT_NE(refusal(s).find(c.message), std::string::npos) << c.message << ": " << refusal(s);
    s.calibration_error.*c.field = c.ok;
    EXPECT_EQ(refusal(s), "") << c.message;
  }
}

// The uneven box is checked whatever the material, so that a mistyped box is not silently
// ignored until the material is changed to an uneven one.
TEST(Catalogue, AnUnevenBoxIsCheckedWhateverTheMaterial) {
  Scenario good = namedScenario("mono-straight-tape-0.15m");
  ASSERT_EQ(good.scene.ground.material.find("_uneven"), std::string::npos);
  ASSERT_NO_THROW(good.validate());
  const std::vector<std::pair<std::function<void(UnevenBoxParams&)>, std::string>> bad = {
      {[](UnevenBoxParams& b) { b.holes = -1; }, "holes must be in [0, 1000]"},
      {[](UnevenBoxParams& b) { b.holes = 1001; }, "holes must be in [0, 1000]"},
      {[](UnevenBoxParams& b) { b.min_radius_m = 0.2; }, "0 < min_radius_m <= max_radius_m"},
      {[](UnevenBoxParams& b) { b.x1 = b.x0; }, "the box is empty"},
      {[](UnevenBoxParams& b) { b.peak_to_peak_m = -0.01; }, "peak_to_peak_m must be >= 0"},
      {[](UnevenBoxParams& b) { b.albedo_per_m = std::numeric_limits<double>::quiet_NaN(); }, "finite"},
      {[](UnevenBoxParams& b) { b.mound_fraction = std::numeric_limits<double>::infinity(); }, "finite"},
  };
  for (const auto& [change, message] : bad) {
    Scenario s = good;
    change(s.scene.ground.uneven_box);
    const std::string why = refusal(s);
    EXPECT_NE(why.find("scene.ground.uneven_box: "), std::string::npos) << why;
    EXPECT_NE(why.find(message), std::string::npos) << why;
    // The material itself refuses the same box.
    std::string direct;
    EXPECT_FALSE(s.scene.ground.uneven_box.Check(&direct));
    EXPECT_THROW(unevenBoxRelief(s.scene.ground.uneven_box, 1), InvalidArgument);
  }
  // (Every named scenario, uneven or not, still validates: Catalogue.EveryNameResolvesWithADescription.)
}

TEST(Catalogue, PatternsAndKnownFrameCounts) {
  const Scenario tape = namedScenario("mono-straight-tape-3.05m");
  ASSERT_EQ(tape.path.size(), 1u);
  EXPECT_DOUBLE_EQ(tape.path[0].distance_m, 20 * 0.1524);  // snapped to the tape grid
  EXPECT_DOUBLE_EQ(tape.path[0].speed_mps, 0.11);
  EXPECT_DOUBLE_EQ(tape.sensor.rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(namedScenario("mono-straight-sand-0.5m").path[0].distance_m, 0.5);
  const Scenario spin = namedScenario("mono-spin-180");
  ASSERT_EQ(spin.path.size(), 1u);
  EXPECT_NEAR(spin.path[0].angle_rad, -kPi, 1e-12);  // clockwise
  EXPECT_NEAR(spin.path[0].rate_radps, deg2rad(3.0), 1e-12);
  EXPECT_THROW(namedScenario("no-such-scenario"), InvalidArgument);
  EXPECT_THROW(namedScenario("mono-straight-lava-1m"), InvalidArgument);

  Scenario lathe = namedScenario("lathe-sugar-beet-weeds-uneven");
  lathe.render.supersampling = 1;
  const SequenceSimulator sim(lathe);
  EXPECT_EQ(sim.frameCount(), 71u);
  EXPECT_EQ(sim.cameraCount(), 2u);
  EXPECT_NEAR(sim.pose(70).translation().x(), 0.7, 1e-9);
  EXPECT_NEAR(sim.pose(1).translation().x(), 0.01, 1e-9);
  // The uneven box reaches ~90 mm below the soil.
  EXPECT_LT(sim.scene().ground->minHeight(), -0.06);
  const SequenceSimulator dyn(namedScenario("stereo-dynamic-5hz"));
  EXPECT_EQ(dyn.frameCount(), 36u);
  EXPECT_EQ(dyn.droppedCount(), 3u);
}

TEST(Scene, QuarterTurnPermutesTexelsExactly) {
  const MaterialPtr base = makeMaterial("sugar_beet", 5);
  const Eigen::Vector2d offset(0.25, -0.1);
  for (int k = 1; k <= 3; ++k) {
    const MaterialPtr rot = makeTransformedMaterial(base, k, offset);
    TileRequest req{0.31, -0.17, 0.004, 8};
    std::vector<float> a(64), h(64);
    rot->fillTile(req, a.data(), h.data());
    const double c = std::cos(k * kPi / 2), s = std::sin(k * kPi / 2);
    for (int j = 0; j < 8; j += 3)
      for (int i = 0; i < 8; i += 3) {
        const double wx = req.x0 + (i + 0.5) * req.texel_m, wy = req.y0 + (j + 0.5) * req.texel_m;
        const double mx = c * wx - s * wy + offset.x(), my = s * wx + c * wy + offset.y();
        TileRequest one{mx - 0.5 * req.texel_m, my - 0.5 * req.texel_m, req.texel_m, 1};
        float a1 = 0, h1 = 0;
        base->fillTile(one, &a1, &h1);
        EXPECT_NEAR(a[j * 8 + i], a1, 1e-5) << k << " " << i << " " << j;
        EXPECT_NEAR(h[j * 8 + i], h1, 1e-6) << k << " " << i << " " << j;
      }
  }
}

TEST(Scene, AisleBenchesAndShadowsAreBuilt) {
  const Scenario s = namedScenario("mono-aisle-3m");
  const auto scene = buildScene(s);
  ASSERT_EQ(scene->boxes.size(), 2u);
  EXPECT_NEAR(scene->boxes[0].min_w.y() - scene->boxes[1].max_w.y(), 0.53, 1e-12);
  EXPECT_NEAR(scene->boxes[0].max_w.z(), 0.75, 1e-12);
  ASSERT_EQ(scene->shadows.size(), 1u);
  EXPECT_EQ(scene->shadows[0].frame, ShadowCaster::Frame::kBody);
  Scenario photo = s;
  photo.scene.ground.material = "photo";
  EXPECT_THROW(buildScene(photo), InvalidArgument);  // no photo given
  cv::Mat img(64, 64, CV_8UC1);
  cv::randu(img, 0, 255);
  EXPECT_NO_THROW(buildScene(photo, img));
}

// ---- ground truth self-consistency, from disk only ----

TEST(GroundTruth, MonoFramesAlignThroughTheWrittenGroundHomography) {
  Scenario s;
  s.name = "mono-consistency";
  s.rig = monoRigSeed000();
  s.rig.cameras[0].camera.model = DistortionModel::kRadTan;
  s.rig.cameras[0].camera.distortion = {-0.08, 0.02, 3e-4, -2e-4};
  s.scene.ground.material = "tape_floor";
  s.path = straightDrive(0.3, 0.11);
  s.perturbations.heading_wander_rad = deg2rad(0.3);
  s.perturbations.min_hz = 0.5;
  s.sensor.sensor.noise = true;
  s.max_frames = 3;
  const fs::path dir = scratchDir("sim_scenario");
  writeSimulatedSequence(dir, SequenceSimulator(s), 2);

  const ReadBack rb = readBack(dir);
  ASSERT_EQ(rb.frames.size(), 3u);
  ASSERT_EQ(rb.info.cameras.size(), 1u);
  const CameraCalibration& calib = rb.info.cameras[0];
  EXPECT_TRUE(calib.ground_referenced);
  ASSERT_EQ(rb.gt.size(), 3u);
  EXPECT_LT(rb.gt[0].T_w_b.log().norm(), 1e-12);  // the world is the body at frame 0
  const SE3d* T_w_b0 = gtAt(rb.gt, rb.frames[0].t_ns);
  const SE3d* T_w_b2 = gtAt(rb.gt, rb.frames[2].t_ns);
  ASSERT_TRUE(T_w_b0 && T_w_b2);
  const SE3d T_b0_b2 = T_w_b0->inverse() * *T_w_b2;
  EXPECT_GT(T_b0_b2.translation().x(), 0.02);
  const cv::Mat a = undistort(rb.frames[0].left, calib.camera);
  const cv::Mat b = undistort(rb.frames[2].left, calib.camera);
  const Eigen::Matrix3d K = calib.camera.K();
  const cv::Rect roi(160, 300, 320, 160);
  const double good = homographyResidual(a, b, groundHomography(K, calib.T_BS, T_b0_b2), roi);
  EXPECT_LT(good, 0.05);
  const double wrong = homographyResidual(
      a, b, groundHomography(K, calib.T_BS, T_b0_b2 * SE3d::fromYaw(0.0, {0.003, 0.0, 0.0})), roi);
  EXPECT_GT(wrong, 0.3);
  RecordProperty("residual_px", std::to_string(good));
}

TEST(GroundTruth, DownwardStereoFramesAlignThroughTheWrittenGroundHomography) {
  Scenario s;
  s.name = "stereo-consistency";
  s.rig = downStereoRigSeed001(0.1);
  s.scene.ground.material = "lathe_dots";
  s.path = straightDrive(0.05, 0.1);
  s.sensor.rate_hz = 10.0;
  s.max_frames = 2;
  const fs::path dir = scratchDir("sim_scenario");
  writeSimulatedSequence(dir, SequenceSimulator(s), 2);

  const ReadBack rb = readBack(dir);
  ASSERT_EQ(rb.frames.size(), 2u);
  ASSERT_EQ(rb.info.cameras.size(), 2u);
  ASSERT_FALSE(rb.frames[0].right.empty());
  const CameraCalibration& c0 = rb.info.cameras[0];
  const CameraCalibration& c1 = rb.info.cameras[1];
  const SE3d* T_w_b0 = gtAt(rb.gt, rb.frames[0].t_ns);
  const SE3d* T_w_b1 = gtAt(rb.gt, rb.frames[1].t_ns);
  ASSERT_TRUE(T_w_b0 && T_w_b1);
  const SE3d T_b0_b1 = T_w_b0->inverse() * *T_w_b1;
  EXPECT_NEAR(T_b0_b1.translation().x(), 0.01, 1e-9);
  const cv::Rect roi(160, 120, 320, 240);
  const Eigen::Matrix3d K = c0.camera.K();
  // Consecutive left frames.
  const double good = homographyResidual(rb.frames[0].left, rb.frames[1].left,
                                         groundHomography(K, c0.T_BS, T_b0_b1), roi);
  EXPECT_LT(good, 0.05);
  const double wrong = homographyResidual(
      rb.frames[0].left, rb.frames[1].left,
      groundHomography(K, c0.T_BS, T_b0_b1 * SE3d::fromYaw(0.0, {0.003, 0.0, 0.0})), roi);
  EXPECT_GT(wrong, 0.3);
  // Left vs right of the same frame: the right camera is the left one moved by
  // T_BS1 T_BS0^-1 in the body frame.
  const SE3d T_left_to_right = c1.T_BS * c0.T_BS.inverse();
  const double lr = homographyResidual(rb.frames[0].left, rb.frames[0].right,
                                       groundHomography(K, c0.T_BS, T_left_to_right), roi);
  EXPECT_LT(lr, 0.05);
  const double lr_wrong = homographyResidual(
      rb.frames[0].left, rb.frames[0].right,
      groundHomography(K, c0.T_BS, SE3d::fromYaw(0.0, {0.0, -0.003, 0.0}) * T_left_to_right), roi);
  EXPECT_GT(lr_wrong, 0.3);
}

// ---- determinism, threads, drops, calibration error ----

TEST(Simulator, SameSeedGivesIdenticalPngsForAnyThreadCount) {
  Scenario s = smallScenario(11);
  s.max_frames = 4;
  const fs::path root = scratchDir("sim_scenario");
  writeSimulatedSequence(root / "a", SequenceSimulator(s), 1);
  writeSimulatedSequence(root / "b", SequenceSimulator(s), 2);
  s.seed = 12;
  writeSimulatedSequence(root / "c", SequenceSimulator(s), 2);
  int compared = 0;
  for (const auto& e : fs::directory_iterator(root / "a" / "cam0" / "data")) {
    const std::string name = e.path().filename().string();
    const std::string a = slurp(e.path());
    ASSERT_FALSE(a.empty());
    EXPECT_EQ(a, slurp(root / "b" / "cam0" / "data" / name)) << name;
    EXPECT_NE(a, slurp(root / "c" / "cam0" / "data" / name)) << name;
    ++compared;
  }
  EXPECT_EQ(compared, 4);
  EXPECT_EQ(slurp(root / "a" / "groundtruth.tum"), slurp(root / "b" / "groundtruth.tum"));
  // The on-demand API gives the same images as the batch run.
  const SequenceSimulator sim(smallScenario(11));
  auto seq = openSequence(root / "a");
  const auto f0 = seq->next();
  ASSERT_TRUE(f0);
  EXPECT_EQ(cv::norm(sim.renderFrame(0)[0], f0->left, cv::NORM_INF), 0.0);
}

TEST(Simulator, DroppedFramesAreMissingFromTheImagesButNotFromTheGroundTruth) {
  Scenario s = smallScenario(5);
  s.path = straightDrive(0.6, 0.11);
  s.max_frames = 10;
  s.sensor.dropped_frames = {2, 7};
  s.sensor.drop_probability = 0.2;
  const SequenceSimulator sim(s);
  const fs::path dir = scratchDir("sim_scenario");
  const RunSummary r = writeSimulatedSequence(dir, sim, 2);
  EXPECT_TRUE(sim.isDropped(2) && sim.isDropped(7));
  EXPECT_FALSE(sim.isDropped(0));
  EXPECT_EQ(r.frames_dropped, sim.droppedCount());
  EXPECT_EQ(r.frames_rendered + r.frames_dropped, 10u);
  const ReadBack rb = readBack(dir);
  EXPECT_EQ(rb.frames.size(), 10u - sim.droppedCount());
  ASSERT_EQ(rb.gt.size(), 10u);
  std::set<TimeNs> written;
  for (const Frame& f : rb.frames) written.insert(f.t_ns);
  for (std::size_t k = 0; k < 10; ++k) {
    EXPECT_EQ(rb.gt[k].t_ns, s.start_time_ns + static_cast<TimeNs>(k) * 100'000'000);
    EXPECT_EQ(written.count(rb.gt[k].t_ns) == 0, sim.isDropped(k)) << k;
  }
  // The same seed drops the same frames; the TUM file holds the same poses.
  EXPECT_EQ(SequenceSimulator(s).droppedCount(), sim.droppedCount());
  const Trajectory tum = readTrajectory(dir / "groundtruth.tum").trajectory;
  ASSERT_EQ(tum.size(), 10u);
  EXPECT_EQ(tum[9].t_ns, rb.gt[9].t_ns);
  EXPECT_LT((tum[9].T_w_b.translation() - rb.gt[9].T_w_b.translation()).norm(), 1e-12);
}

TEST(Simulator, CalibrationErrorAppearsInTheWrittenSensorYaml) {
  Scenario s;
  s.rig = downStereoRigSeed001(0.1);
  s.render.supersampling = 1;
  CalibrationError& e = s.calibration_error;
  e.focal_rel = 0.01;
  e.cx_px = 1.5;
  e.cy_px = -2.0;
  e.height_m = 0.004;
  e.roll_rad = deg2rad(0.3);
  e.pitch_rad = deg2rad(-0.5);
  e.yaw_rad = deg2rad(0.2);
  e.baseline_rel = -0.02;
  const SequenceSimulator sim(s);
  const fs::path dir = scratchDir("sim_scenario");
  { AslWriter writer(dir, sim); }  // writes the calibrations, no frames
  std::vector<CameraCalibration> c;
  for (const char* cam : {"cam0", "cam1"})
    c.push_back(readCameraCalibration(dir / cam / "sensor.yaml"));
  const Eigen::Matrix3d R_err =
      SE3d::fromRollPitchYaw(e.roll_rad, e.pitch_rad, e.yaw_rad).rotation();
  for (int i = 0; i < 2; ++i) {
    const RigCamera& t = s.rig.cameras[static_cast<std::size_t>(i)];
    EXPECT_NEAR(c[i].camera.fx, 574.0 * 1.01, 1e-9);
    EXPECT_NEAR(c[i].camera.fy, 574.0 * 1.01, 1e-9);
    EXPECT_NEAR(c[i].camera.cx, 319.5 + 1.5, 1e-9);
    EXPECT_NEAR(c[i].camera.cy, 239.5 - 2.0, 1e-9);
    EXPECT_NEAR(c[i].T_BS.translation().z(), 0.453 + 0.004, 1e-9);
    EXPECT_NEAR(
        Eigen::AngleAxisd(c[i].T_BS.rotation() * (R_err * t.T_BS.rotation()).transpose()).angle(),
        0.0, 1e-9);
    EXPECT_TRUE(c[i].ground_referenced);
  }
  const double baseline = (c[0].T_BS.translation() - c[1].T_BS.translation()).norm();
  EXPECT_NEAR(baseline, 0.1 * 0.98, 1e-9);
  // Without an error the written calibration is the rendering camera.
  const auto exact = SequenceSimulator(smallScenario()).writtenCalibrations();
  EXPECT_EQ(exact[0].camera.fx, smallMonoRig().cameras[0].camera.fx);
}

TEST(Simulator, BlurExposureAndClosedLoopRender) {
  Scenario s = smallScenario(2);
  s.sensor.shutter_s = 0.05;
  s.sensor.blur_samples = 4;
  s.sensor.exposure_amplitude = 0.3;
  s.sensor.exposure_period_s = 0.8;
  s.sensor.sensor.noise = false;
  const SequenceSimulator blurred(s);
  Scenario sharp_s = s;
  sharp_s.sensor.shutter_s = 0.0;
  const SequenceSimulator sharp(sharp_s);
  EXPECT_GT(cv::norm(blurred.renderFrame(1)[0], sharp.renderFrame(1)[0], cv::NORM_L1), 0.0);
  EXPECT_NEAR(blurred.exposureScale(secondsToNs(0.2)), 1.3, 1e-9);
  // renderAt at frame 1's pose and time equals the unblurred frame when noise is off.
  EXPECT_EQ(cv::norm(sharp.renderAt(sharp.pose(1), sharp.frameTime(1))[0], sharp.renderFrame(1)[0],
                     cv::NORM_INF),
            0.0);
  EXPECT_THROW(blurred.renderFrame(99), InvalidArgument);
}

// ---- scenario files ----

TEST(ScenarioYaml, RoundTripKeepsEveryField) {
  std::vector<Scenario> all = {namedScenario("stereo-dynamic-5hz"),
                               namedScenario("mono-square-1.5m"), namedScenario("stereo-field-5m"),
                               namedScenario("mono-aisle-3m")};
  Scenario custom = smallScenario(77);
  custom.description = "a \"quoted\" description";
  custom.scene.moving_shadows.push_back({});
  custom.scene.moving_boxes.push_back({});
  custom.calibration_error.focal_rel = 0.02;
  custom.calibration_error.pitch_rad = deg2rad(0.7);
  custom.sensor.dropped_frames = {1, 4};
  custom.path = spinInPlace(-deg2rad(45), deg2rad(3));
  Segment pause;
  pause.kind = Segment::Kind::kPause;
  pause.duration_s = 0.5;
  custom.path.push_back(pause);
  custom.path.push_back(latheSteps(3, 0.01, 1.0)[0]);
  all.push_back(custom);
  for (const Scenario& s : all) {
    const std::string text = scenarioToYaml(s);
    const Scenario back = parseScenarioYaml(text, "rt.yaml");
    // Text identical except T_BS, whose rotation is re-orthonormalised on reading (1 ulp).
    auto withoutTBS = [](const std::string& t) {
      std::istringstream in(t);
      std::string out, line;
      while (std::getline(in, line))
        if (line.find("T_BS:") == std::string::npos) out += line + "\n";
      return out;
    };
    EXPECT_EQ(withoutTBS(scenarioToYaml(back)), withoutTBS(text)) << s.name;
    EXPECT_EQ(back.name, s.name);
    EXPECT_EQ(back.seed, s.seed);
    EXPECT_EQ(back.rig.cameras.size(), s.rig.cameras.size());
    EXPECT_LT((back.rig.cameras[0].T_BS.matrix() - s.rig.cameras[0].T_BS.matrix()).norm(), 1e-12);
    EXPECT_EQ(back.rig.cameras[0].camera.distortion, s.rig.cameras[0].camera.distortion);
    ASSERT_EQ(back.path.size(), s.path.size());
    for (std::size_t i = 0; i < s.path.size(); ++i) {
      EXPECT_EQ(back.path[i].kind, s.path[i].kind);
      EXPECT_NEAR(back.path[i].angle_rad, s.path[i].angle_rad, 1e-12);
      EXPECT_NEAR(back.path[i].distance_m, s.path[i].distance_m, 1e-15);
    }
    EXPECT_EQ(back.sensor.dropped_frames, s.sensor.dropped_frames);
    EXPECT_NEAR(back.perturbations.roll_rad, s.perturbations.roll_rad, 1e-15);
    EXPECT_NEAR(back.calibration_error.pitch_rad, s.calibration_error.pitch_rad, 1e-15);
    EXPECT_EQ(back.scene.moving_boxes.size(), s.scene.moving_boxes.size());
    EXPECT_EQ(back.scene.aisle.enabled, s.scene.aisle.enabled);
    EXPECT_EQ(back.scene.ground.quarter_turns, s.scene.ground.quarter_turns);
  }
}

TEST(ScenarioYaml, BaseAndDefaults) {
  const Scenario s = parseScenarioYaml(
      "base: lathe-soil-flat\nseed: 9\nsensor: {rate_hz: 2}\nrig:\n  cameras:\n    - {intrinsics: "
      "[500, 500, 320, 240]}\n",
      "b.yaml");
  EXPECT_EQ(s.seed, 9u);
  EXPECT_DOUBLE_EQ(s.sensor.rate_hz, 2.0);
  ASSERT_EQ(s.rig.cameras.size(), 1u);  // the list replaces the base's, merged by index
  EXPECT_DOUBLE_EQ(s.rig.cameras[0].camera.fx, 500.0);
  EXPECT_NEAR(s.rig.cameras[0].T_BS.translation().y(), 0.05, 1e-12);  // from the base's cam0
  EXPECT_EQ(s.scene.ground.material, "soil");
  const Scenario mount = parseScenarioYaml(
      "rig:\n  preset: stereo-seed001\n  baseline_m: 0.06\npath:\n  segments:\n    - {kind: spin, "
      "angle_deg: -90, "
      "rate_deg_s: 3}\n",
      "m.yaml");
  EXPECT_NEAR(mount.rig.cameras[1].T_BS.translation().y(), -0.03, 1e-12);
  EXPECT_NEAR(mount.path[0].angle_rad, -kPi / 2, 1e-12);
  EXPECT_EQ(mount.name, "m");
}

TEST(ScenarioYaml, BadFilesNameFileAndLine) {
  auto expectError = [](const std::string& text, int line, const std::string& what) {
    try {
      parseScenarioYaml(text, "bad.yaml");
      ADD_FAILURE() << "no error for:\n" << text;
    } catch (const IoError& e) {
      EXPECT_EQ(e.file(), "bad.yaml") << e.what();
      if (line > 0) {
        EXPECT_EQ(e.line(), line) << e.what();
      }
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectError("seed: 1\nsensor:\n  rate_hz: 5\n  ratehz: 3\n", 4, "unknown key 'ratehz'");
  expectError("seed: 1\nsensor: [1, 2\n", 0, "malformed YAML");
  expectError("scene:\n  ground:\n    material: lava\n", 3, "unknown material 'lava'");
  expectError("base: no-such\n", 1, "unknown scenario");
  expectError("sensor:\n  rate_hz: fast\n", 2, "expected a number");
  expectError("sensor:\n  rate_hz: -1\n", 0, "rate_hz");
  expectError("path:\n  segments:\n    - {kind: hop}\n", 3, "unknown kind 'hop'");
  expectError("path:\n  segments:\n    - {kind: spin, distance_m: 1}\n", 3,
              "unknown key 'distance_m'");
  expectError("rig:\n  cameras:\n    - {intrinsics: [1, 2]}\n", 3, "expected 4 numbers");
  // Keys of earlier versions' march, now gone, are named as such.
  expectError("render:\n  supersampling: 2\n  march_step_texels: 2\n", 3, "no longer used");
  expectError("- 1\n- 2\n", 0, "map");
  EXPECT_THROW(readScenarioYaml("/nonexistent/scenario.yaml"), IoError);
  EXPECT_THROW(loadScenario("/nonexistent/scenario.yaml"), IoError);
  EXPECT_THROW(loadScenario("no-such-name"), InvalidArgument);
}

TEST(ScenarioYaml, PhotoTexturePathIsResolvedAndLoaded) {
  const fs::path dir = scratchDir("sim_scenario");
  cv::Mat img(64, 64, CV_8UC1);
  cv::randu(img, 0, 255);
  cv::imwrite((dir / "tex.png").string(), img);
  std::ofstream(dir / "photo.yaml")
      << "scene:\n  ground: {material: photo, photo: tex.png, photo_metres_per_pixel: 0.001}\n";
  const Scenario s = readScenarioYaml(dir / "photo.yaml");
  EXPECT_EQ(fs::path(s.scene.ground.photo_path), (dir / "tex.png").lexically_normal());
  const cv::Mat loaded = loadScenarioPhoto(s);
  EXPECT_EQ(loaded.size(), img.size());
  EXPECT_NO_THROW(buildScene(s, loaded));
  Scenario missing = s;
  missing.scene.ground.photo_path = (dir / "nope.png").string();
  EXPECT_THROW(loadScenarioPhoto(missing), IoError);
}

TEST(AslWriter, UnwritableFolderIsAnIoErrorNamingIt) {
  const fs::path dir = scratchDir("sim_scenario");
  std::ofstream(dir / "file") << "x";
  const SequenceSimulator sim(smallScenario());
  try {
    AslWriter w(dir / "file" / "out", sim);
    ADD_FAILURE() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "file").string()), std::string::npos) << e.what();
  }
}

// ---- the command line ----

#ifdef AGRIVO_CLI_PATH
TEST(CliSimulate, ListShowsTheCatalogue) {
  const auto r = agrivo::test::runCli("simulate --list");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name :
       {"mono-straight-tape-3.05m", "mono-spin-180", "lathe-sugar-beet-weeds-uneven",
        "stereo-dynamic-5hz", "stereo-field-5m", "mono-aisle-3m"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
}

TEST(CliSimulate, TinyRunWritesARerunnableSequence) {
  const fs::path dir = scratchDir("sim_scenario");
  writeScenarioYaml(dir / "tiny.yaml", smallScenario(4));
  const auto r = agrivo::test::runCli("simulate '" + (dir / "tiny.yaml").string() + "' -o '" +
                                      (dir / "out").string() + "' --frames 2 --threads 2 --seed 8");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE((r.out + r.err).find("frames/s"), std::string::npos) << r.err;
  const ReadBack rb = readBack(dir / "out");
  EXPECT_EQ(rb.frames.size(), 2u);
  const Scenario resolved = readScenarioYaml(dir / "out" / "scenario.yaml");
  EXPECT_EQ(resolved.seed, 8u);
  EXPECT_EQ(resolved.max_frames, 2);
  // Re-running the written scenario gives the same images.
  const auto again = agrivo::test::runCli("simulate '" + (dir / "out" / "scenario.yaml").string() +
                                          "' -o '" + (dir / "again").string() + "'");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  for (const Frame& f : rb.frames)
    EXPECT_EQ(slurp(f.left_path), slurp(dir / "again" / "cam0" / "data" / f.left_path.filename()));
}

TEST(CliSimulate, ErrorsAndUsage) {
  EXPECT_EQ(agrivo::test::runCli("simulate").exit_code, 2);
  EXPECT_EQ(agrivo::test::runCli("simulate mono-spin-90").exit_code, 2);  // no -o
  const auto bad = agrivo::test::runCli("simulate no-such-scenario -o /tmp/agrivo-never");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("no-such-scenario"), std::string::npos) << bad.err;
  const auto cfg = agrivo::test::runCli("simulate lathe-soil-flat --print-config");
  ASSERT_EQ(cfg.exit_code, 0) << cfg.err;
  EXPECT_NE(cfg.out.find("kind: steps"), std::string::npos) << cfg.out;
}
#endif

}  // namespace agrivo::sim::test
