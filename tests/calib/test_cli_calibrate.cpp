// agrivo calibrate as a user runs it: real OpenCV images, simulated ground boards, bad input.
#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/calibration_io.h"
#include "agrivo/sim/scenario.h"
#include "cli/cli_runner.h"
#include "sim_board.h"

namespace agrivo {
namespace {

namespace fs = std::filesystem;
using test::runCli;

using test::quoted;

std::string data(const std::string& pattern) {
  return quoted(test::sharedData() / "opencv" / "chessboard_stereo" / pattern);
}

TEST(CalibrateCli, HelpExplainsTheThreeCommands) {
  const auto r = runCli("calibrate --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* w : {"intrinsics", "stereo", "ground"}) EXPECT_NE(r.out.find(w), std::string::npos) << w;
  const auto i = runCli("calibrate intrinsics --help");
  EXPECT_EQ(i.exit_code, 0);
  EXPECT_NE(i.out.find("charuco"), std::string::npos);
  EXPECT_NE(i.out.find("--fix-aspect"), std::string::npos);
  const auto g = runCli("calibrate ground --help");
  EXPECT_EQ(g.exit_code, 0);
  EXPECT_NE(g.out.find("--board-pose"), std::string::npos);
  EXPECT_NE(g.out.find("--distance"), std::string::npos);
}

TEST(CalibrateCli, IntrinsicsOnTheRealImagesWritesBothFiles) {
  const fs::path dir = test::scratchDir("calib_cli");
  const auto r = runCli("calibrate intrinsics --images " + data("left*.jpg") +
                        " --board 9x6 --square 0.025 --fix-aspect -o " + quoted(dir / "sensor.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("RMS 0.3926 px"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("left02.jpg"), std::string::npos);
  EXPECT_NE(r.out.find("coverage"), std::string::npos);
  EXPECT_NE(r.out.find("fisheye"), std::string::npos);
  for (const char* f : {"sensor.yaml", "sensor.opencv.yml"}) {
    const CameraCalibration c = readCameraCalibration(dir / f);
    EXPECT_NEAR(c.camera.fx, 535.9157, 0.005 * 535.9157) << f;
    EXPECT_NEAR(c.camera.cy, 235.5708, 0.005 * 235.5708) << f;
    EXPECT_EQ(c.camera.model, DistortionModel::kRadTan);
  }
}

// An output folder that cannot be made is a clear error naming it, not an internal one.
TEST(CalibrateCli, AnOutputFolderThatCannotBeMadeIsAClearError) {
  const fs::path dir = test::scratchDir("calib_cli_out");
  {
    std::ofstream file(dir / "a_file");
    file << "not a folder\n";
  }
  const auto r = runCli("calibrate intrinsics --images " + data("left*.jpg") + " --board 9x6 --square 0.025 -o " +
                        quoted(dir / "a_file" / "sub" / "sensor.yaml"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find((dir / "a_file" / "sub").string() + ": cannot create folder"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
}

// Numbers that are given but unusable are named as such (not as missing), before any image is read.
TEST(CalibrateCli, BadDistancesAndPosesAreUsageErrorsNamingTheValue) {
  const fs::path dir = test::scratchDir("calib_cli_numbers");
  {
    std::ofstream yaml(dir / "sensor.yaml");
    yaml << "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
            "  data: [0.0, -0.342, 0.9397, 0.2, -1.0, 0.0, 0.0, 0.0, 0.0, -0.9397, -0.342, 0.9, 0.0, 0.0, 0.0, 1.0]\n"
            "body_frame: ground\nrate_hz: 10.0\nresolution: [640, 480]\ncamera_model: pinhole\n"
            "intrinsics: [535.0, 535.0, 319.5, 239.5]\ndistortion_model: radtan\n"
            "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";
  }
  const std::string ground =
      "calibrate ground --camera " + quoted(dir / "sensor.yaml") + " -o " + quoted(dir / "out.yaml");
  const std::string drive = ground + " --drive " + quoted(dir / "no_drive");
  for (const std::pair<std::string, std::string>& c : std::vector<std::pair<std::string, std::string>>{
           {drive + " --distance -1", "--distance: the distance driven must be a positive number of metres, got -1"},
           {drive + " --distance 0", "--distance: the distance driven must be a positive number of metres, got 0"},
           {drive + " --distance nan", "got nan"},
           {drive + " --distance 0.5 --distance-std -0.01", "--distance-std: the tolerance must be >= 0 m"},
           {ground + " --images " + data("left*.jpg") + " --board-pose nan,0,0", "'nan' is not a finite number"},
           {ground + " --images " + data("left*.jpg") + " --board-pose 1,2", "is not X,Y,YAW_DEG[,Z]"},
           {ground + " --pair a.png b.png --camera-motion 0,0,inf,0,0,0", "'inf' is not a finite number"}}) {
    const auto r = runCli(c.first);
    EXPECT_EQ(r.exit_code, 2) << c.first << "\n" << r.err;
    EXPECT_NE(r.err.find(c.second), std::string::npos) << c.first << "\n" << r.err;
    EXPECT_EQ(r.out.find("board images"), std::string::npos) << "the images were searched first: " << c.first;
  }
  EXPECT_NE(runCli(drive).err.find("--distance (the known distance driven, m) is required"), std::string::npos);
}

TEST(CalibrateCli, WrongBoardSizeIsReportedPerImageAndOverall) {
  const fs::path dir = test::scratchDir("calib_cli");
  const auto r = runCli("calibrate intrinsics --images " + data("left0[1-3].jpg") + " --board 8x5 -o " +
                        quoted(dir / "s.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("found in none of the 3"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "s.yaml"));
}

TEST(CalibrateCli, TooFewViewsAndUntrustworthyResultsAreNotWritten) {
  const fs::path dir = test::scratchDir("calib_cli");
  const auto two = runCli("calibrate intrinsics --images " + data("left0[12].jpg") + " -o " + quoted(dir / "a.yaml"));
  EXPECT_EQ(two.exit_code, 1);
  EXPECT_NE(two.err.find("only 2 usable view"), std::string::npos) << two.err;
  EXPECT_FALSE(fs::exists(dir / "a.yaml"));
  const auto four = runCli("calibrate intrinsics --images " + data("left0[1-4].jpg") + " -o " + quoted(dir / "b.yaml"));
  EXPECT_EQ(four.exit_code, 1);
  EXPECT_NE(four.out.find("NOT trustworthy"), std::string::npos) << four.out;
  EXPECT_NE(four.err.find("nothing written"), std::string::npos) << four.err;
  EXPECT_FALSE(fs::exists(dir / "b.yaml"));
  const auto forced =
      runCli("calibrate intrinsics --images " + data("left0[1-4].jpg") + " --force -o " + quoted(dir / "b.yaml"));
  EXPECT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_NE(forced.err.find("warning"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "b.yaml"));
}

TEST(CalibrateCli, UsageErrorsExitTwo) {
  EXPECT_EQ(runCli("calibrate intrinsics --board 9x6 -o x.yaml").exit_code, 2);  // no --images
  EXPECT_EQ(runCli("calibrate intrinsics --images " + data("left*.jpg") + " --board 9-6 -o x.yaml").exit_code, 2);
  EXPECT_EQ(runCli("calibrate intrinsics --images " + data("left*.jpg") + " --board 7x7 -o x.yaml").exit_code, 2);
  EXPECT_EQ(runCli("calibrate ground --camera x.yaml -o y.yaml").exit_code, 2);  // no method
  const auto missing = runCli("calibrate intrinsics --images /nonexistent/dir -o x.yaml");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/dir"), std::string::npos);
}

TEST(CalibrateCli, StereoOnTheRealPairsWritesTheRig) {
  const fs::path dir = test::scratchDir("calib_cli");
  const auto r = runCli("calibrate stereo --left " + data("left*.jpg") + " --right " + data("right*.jpg") +
                        " --fix-aspect -o " + quoted(dir));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("baseline"), std::string::npos);
  EXPECT_NE(r.out.find("leave-one-pair-out"), std::string::npos);
  EXPECT_NE(r.out.find("epipolar"), std::string::npos);
  const CameraCalibration c0 = readCameraCalibration(dir / "cam0" / "sensor.yaml");
  const CameraCalibration c1 = readCameraCalibration(dir / "cam1" / "sensor.yaml");
  EXPECT_LT(c0.T_BS.translation().norm(), 1e-12);
  EXPECT_NEAR((c0.T_BS.inverse() * c1.T_BS).translation().x(), 0.0836, 0.002);
}

TEST(CalibrateCli, GroundFromASimulatedBoard) {
  // Seed 000's rig with a true mounting slightly off the nominal one; the input file has the
  // nominal T_BS, the board images show the true one.
  const fs::path dir = test::scratchDir("calib_cli");
  const sim::Rig rig = sim::monoRigSeed000();
  const SE3d T_true = cameraMountPose(0.2, 0.0, 0.912, deg2rad(21.0), deg2rad(0.7), deg2rad(0.4));
  CameraCalibration in;
  in.name = "cam0";
  in.camera = rig.cameras[0].camera;
  in.T_BS = rig.cameras[0].T_BS;
  in.has_T_BS = true;
  in.ground_referenced = true;
  writeSensorYaml(dir / "nominal.yaml", in);
  fs::create_directories(dir / "ground");
  const std::vector<std::array<double, 3>> places = {{1.3, -0.32, 90.0}, {1.45, -0.55, 101.0}};
  std::string poses;
  for (std::size_t k = 0; k < places.size(); ++k) {
    const auto& p = places[k];
    const cv::Mat img = test::renderBoard(in.camera, T_true, test::boardAt(p[0], p[1], deg2rad(p[2]), 0.08), 20 + k);
    cv::imwrite((dir / "ground" / ("g" + std::to_string(k) + ".png")).string(), img);
    poses += " --board-pose " + std::to_string(p[0]) + "," + std::to_string(p[1]) + "," + std::to_string(p[2]);
  }
  const std::string camera_and_images =
      "calibrate ground --camera " + quoted(dir / "nominal.yaml") + " --images " + quoted(dir / "ground");
  const auto r = runCli(camera_and_images + " --board 9x6 --square 0.08" + poses + " -o " + quoted(dir / "out.yaml"));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("change from nominal.yaml"), std::string::npos) << r.out;
  const CameraCalibration out = readCameraCalibration(dir / "out.yaml");
  ASSERT_TRUE(out.has_T_BS);
  EXPECT_TRUE(out.ground_referenced);
  EXPECT_NEAR(out.T_BS.translation().z(), 0.912, 0.002);
  EXPECT_LT(rad2deg((T_true.inverse() * out.T_BS).rotationAngle()), 0.1);
  // A wrong board size for these images is reported, not a crash.
  const auto bad =
      runCli(camera_and_images + " --board 8x6 --square 0.08 --board-pose 1,0,0 -o " + quoted(dir / "bad.yaml"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_FALSE(bad.err.empty());
  EXPECT_FALSE(fs::exists(dir / "bad.yaml"));
}

}  // namespace
}  // namespace agrivo
