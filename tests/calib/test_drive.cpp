// Acceptance: the camera's mounting calibrated on simulated images gives the mono ground
// odometer the right distance on a straight drive (seed 000's rig over the tape floor).
//  1. A board on the ground -> T_BS -> the odometer over the drive: distance within 0.3 %.
//  2. The drive itself (known distance) refines a wrong nominal height and pitch.
#include <gtest/gtest.h>

#include "agrivo/calib/drive.h"
#include "agrivo/calib/ground.h"
#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"
#include "agrivo/io/calibration_io.h"
#include "cli/cli_runner.h"
#include "sim_board.h"

namespace agrivo::calib {
namespace {

struct Drive {
  std::vector<cv::Mat> images;
  std::vector<TimeNs> stamps;
  double distance_m = 0.0;  // ground-truth displacement
  Camera camera;
  SE3d T_BS;                // true mounting
};

const Drive& drive() {
  static const Drive d = [] {
    Drive out;
    const sim::Scenario s = sim::namedScenario("mono-straight-tape-1.52m");
    sim::SequenceSimulator simulator(s);
    for (std::size_t k = 0; k < simulator.frameCount(); ++k) {
      out.images.push_back(simulator.renderFrame(k)[0]);
      out.stamps.push_back(simulator.frameStamp(k));
      simulator.trimCaches();
    }
    const Trajectory gt = simulator.groundTruth();
    out.distance_m = gt.poses.back().T_w_b.translation().head<2>().norm();
    out.camera = s.rig.cameras[0].camera;
    out.T_BS = s.rig.cameras[0].T_BS;
    return out;
  }();
  return d;
}

FrameSource source(const Drive& d) {
  return [&d](std::size_t k, ImageViewU8* img, TimeNs* t) {
    if (k >= d.images.size()) return false;
    const cv::Mat& m = d.images[k];
    *img = ImageViewU8(m.data, m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step));
    *t = d.stamps[k];
    return true;
  };
}

TEST(DriveAcceptance, BoardCalibratedMountingGivesTheOdometerItsDistance) {
  const Drive& d = drive();
  // Calibrate T_BS from two board views rendered with the true mounting.
  std::vector<GroundBoardView> views;
  BoardSpec spec;
  spec.square_m = 0.08;
  DetectionOptions dopt;
  dopt.subpix_limit_to_spacing = true;
  const std::vector<std::array<double, 3>> places = {{1.3, -0.32, kPi / 2}, {1.45, -0.55, kPi / 2 + 0.2}};
  for (std::size_t k = 0; k < places.size(); ++k) {
    const cv::Mat img =
        test::renderBoard(d.camera, d.T_BS, test::boardAt(places[k][0], places[k][1], places[k][2], 0.08), 40 + k);
    const BoardDetection det = detectBoard(test::viewOf(img), spec, dopt);
    ASSERT_TRUE(det.found);
    views.push_back({makeView(std::to_string(k), det), boardOnGround(places[k][0], places[k][1], places[k][2])});
  }
  const GroundBoardResult g = calibrateGroundFromBoard(d.camera, views);
  ASSERT_TRUE(g.ok);
  for (const MonoGroundOptions& preset : {MonoGroundOptions::defaultPreset(), MonoGroundOptions::seedPreset()}) {
    const DriveRun calibrated = runDrive(d.camera, g.T_BS, source(d), preset);
    const DriveRun truth = runDrive(d.camera, d.T_BS, source(d), preset);
    const double err = (calibrated.displacement_m - d.distance_m) / d.distance_m;
    std::printf("%s preset: true distance %.4f m, odometer with the calibrated T_BS %.4f m (%+.3f %%), with the "
                "true T_BS %.4f m (%+.3f %%)\n",
                toString(preset.method).c_str(), d.distance_m, calibrated.displacement_m, 100 * err,
                truth.displacement_m, 100 * (truth.displacement_m - d.distance_m) / d.distance_m);
    if (preset.method == MonoGroundMethod::kKeyframe) {
      EXPECT_LT(std::abs(err), 0.003);
    }
  }
}

TEST(DriveAcceptance, StraightDriveRefinesAWrongHeightAndPitch) {
  const Drive& d = drive();
  const MountReport t = mountReport(d.T_BS);
  // The nominal mounting is 20 mm too high and 0.8 deg too steep.
  const SE3d nominal = cameraMountPose(t.x_m, t.y_m, t.height_m + 0.02, t.pitch_down_rad + deg2rad(0.8));
  DriveOptions o;
  o.distance_m = d.distance_m;
  o.distance_std_m = 0.002;
  const DriveResult r = refineFromStraightDrive(d.camera, nominal, source(d), o);
  ASSERT_TRUE(r.ok) << (r.problems.empty() ? "" : r.problems[0]);
  for (const DriveRun& run : r.runs)
    std::printf("  pitch %.3f deg height %.4f m: %.4f m lateral %+.4f residual %.4f px (%d tracked, %d lost)\n",
                rad2deg(run.pitch_down_rad), run.height_m, run.displacement_m, run.lateral_m, run.mean_rms_px,
                run.frames_tracked, run.frames_lost);
  std::printf("refined height %.4f m (true %.4f, std %.4f), pitch %.3f deg (true %.3f, observed %d, std %.3f), yaw %.3f "
              "deg; odometer %.4f m before, %.4f m after (true %.4f)\n",
              r.height_m, t.height_m, r.height_std_m, rad2deg(r.pitch_down_rad), rad2deg(t.pitch_down_rad),
              r.pitch_observed, rad2deg(r.pitch_std_rad), rad2deg(r.yaw_rad), r.measured_before_m, r.measured_after_m,
              d.distance_m);
  // The odometer measures the known distance with the refined mounting.
  EXPECT_LT(std::abs(r.measured_after_m - d.distance_m) / d.distance_m, 0.003);
  EXPECT_GT(r.height_std_m, 0.0);
  // Height and pitch found again: the nominal errors were 20 mm and 0.8 deg.
  EXPECT_TRUE(r.pitch_observed);
  EXPECT_NEAR(r.height_m, t.height_m, 0.004);
  EXPECT_NEAR(rad2deg(r.pitch_down_rad), rad2deg(t.pitch_down_rad), 0.15);
}

TEST(DriveAcceptance, CliRefinesASensorYamlFromARecordedDrive) {
  // The user's path: a recorded ASL drive and a sensor.yaml whose height is 20 mm off.
  namespace fs = std::filesystem;
  const fs::path dir = test::scratchDir("calib_drive_cli");
  const auto sim = test::runCli("simulate mono-straight-tape-1.52m --threads 2 -o '" + (dir / "drive").string() + "'");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  CameraCalibration c = readCameraCalibration(dir / "drive" / "cam0" / "sensor.yaml");
  const double true_height = c.T_BS.translation().z();
  c.T_BS.translation().z() += 0.02;
  writeSensorYaml(dir / "nominal.yaml", c);
  // The known distance: the simulator's ground truth (no rendering needed for it).
  const sim::SequenceSimulator simulator(sim::namedScenario("mono-straight-tape-1.52m"));
  const double distance = simulator.groundTruth().poses.back().T_w_b.translation().head<2>().norm();
  const auto r = test::runCli("calibrate ground --camera '" + (dir / "nominal.yaml").string() + "' --drive '" +
                              (dir / "drive").string() + "' --distance " + std::to_string(distance) +
                              " --distance-std 0.002 -o '" + (dir / "refined.yaml").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("refined: height"), std::string::npos) << r.out;
  const CameraCalibration out = readCameraCalibration(dir / "refined.yaml");
  EXPECT_NEAR(out.T_BS.translation().z(), true_height, 0.004);
  // Without the known distance the command says what is missing (usage error).
  const auto bad = test::runCli("calibrate ground --camera '" + (dir / "nominal.yaml").string() + "' --drive '" +
                                (dir / "drive").string() + "' -o '" + (dir / "x.yaml").string() + "'");
  EXPECT_EQ(bad.exit_code, 2);
}

}  // namespace
}  // namespace agrivo::calib
