// Calibration files: the real EuRoC sensor.yaml and OpenCV left_intrinsics.yml parse to their
// published numbers; writers round-trip; bad files fail with messages naming file and key.

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/core.hpp>

#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/calibration_io.h"
#include "io/io_test_util.h"
#include "test_paths.h"

namespace agrivo {
namespace {
namespace fs = std::filesystem;

using test::expectIoError;
using test::writeFile;

const char* kSensorYaml = R"(%YAML:1.0
sensor_type: camera
comment: test cam
T_BS:
  cols: 4
  rows: 4
  data: [1, 0, 0, 0.1,
         0, 1, 0, 0.2,
         0, 0, 1, 0.3,
         0, 0, 0, 1]
rate_hz: 20
resolution: [640, 480]
camera_model: pinhole
intrinsics: [500.0, 501.0, 320.5, 240.5]
distortion_model: radtan
distortion_coefficients: [-0.1, 0.01, 0.001, -0.002]
)";

CameraCalibration sampleCalibration() {
  CameraCalibration c;
  c.name = "down \"cam\"";
  c.camera.width = 1296;
  c.camera.height = 966;
  c.camera.fx = 1100.123456789;
  c.camera.fy = 1101.5;
  c.camera.cx = 647.25;
  c.camera.cy = 482.75;
  c.camera.model = DistortionModel::kRadTan;
  c.camera.distortion = {-0.12, 0.034, 1e-4, -2.5e-5, 0.001};
  c.T_BS = cameraMountPose(0.3, -0.05, 0.85, deg2rad(88.0), deg2rad(-2.0), deg2rad(1.0));
  c.has_T_BS = true;
  c.ground_referenced = true;
  c.rate_hz = 30.0;
  return c;
}

void expectSameCalibration(const CameraCalibration& a, const CameraCalibration& b,
                           bool names = true) {
  if (names) {
    EXPECT_EQ(a.name, b.name);
  }
  EXPECT_EQ(a.camera.width, b.camera.width);
  EXPECT_EQ(a.camera.height, b.camera.height);
  EXPECT_DOUBLE_EQ(a.camera.fx, b.camera.fx);
  EXPECT_DOUBLE_EQ(a.camera.fy, b.camera.fy);
  EXPECT_DOUBLE_EQ(a.camera.cx, b.camera.cx);
  EXPECT_DOUBLE_EQ(a.camera.cy, b.camera.cy);
  EXPECT_EQ(a.camera.model, b.camera.model);
  ASSERT_EQ(a.camera.distortion.size(), b.camera.distortion.size());
  for (std::size_t i = 0; i < a.camera.distortion.size(); ++i)
    EXPECT_DOUBLE_EQ(a.camera.distortion[i], b.camera.distortion[i]);
  EXPECT_EQ(a.has_T_BS, b.has_T_BS);
  EXPECT_EQ(a.ground_referenced, b.ground_referenced);
  EXPECT_LT((a.T_BS.matrix() - b.T_BS.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_DOUBLE_EQ(a.rate_hz, b.rate_hz);
}

TEST(CalibrationIo, RealEurocSensorYaml) {
  const fs::path p = test::sharedData() / "euroc-v101-still/mav0/cam0/sensor.yaml";
  const CameraCalibration c = readCameraCalibration(p);
  EXPECT_EQ(c.format, CalibrationFormat::kSensorYaml);
  EXPECT_EQ(c.name, "VI-Sensor cam0 (MT9M034)");
  EXPECT_EQ(c.camera.width, 752);
  EXPECT_EQ(c.camera.height, 480);
  EXPECT_DOUBLE_EQ(c.camera.fx, 458.654);
  EXPECT_DOUBLE_EQ(c.camera.fy, 457.296);
  EXPECT_DOUBLE_EQ(c.camera.cx, 367.215);
  EXPECT_DOUBLE_EQ(c.camera.cy, 248.375);
  EXPECT_EQ(c.camera.model, DistortionModel::kRadTan);
  ASSERT_EQ(c.camera.distortion.size(), 4u);
  EXPECT_DOUBLE_EQ(c.camera.distortion[0], -0.28340811);
  EXPECT_DOUBLE_EQ(c.camera.distortion[1], 0.07395907);
  EXPECT_DOUBLE_EQ(c.camera.distortion[2], 0.00019359);
  EXPECT_DOUBLE_EQ(c.camera.distortion[3], 1.76187114e-05);
  EXPECT_DOUBLE_EQ(c.rate_hz, 20.0);
  EXPECT_TRUE(c.has_T_BS);
  EXPECT_FALSE(c.ground_referenced);
  EXPECT_NEAR(c.T_BS.translation().x(), -0.0216401454975, 1e-9);
  EXPECT_NEAR(c.T_BS.translation().y(), -0.064676986768, 1e-9);
  EXPECT_NEAR(c.T_BS.translation().z(), 0.00981073058949, 1e-9);
  EXPECT_NEAR(c.T_BS.rotation()(0, 1), -0.999880929698, 1e-6);
}

TEST(CalibrationIo, RealEurocStereoBaseline) {
  const fs::path d = test::sharedData() / "euroc-v101-still/mav0";
  const CameraCalibration c0 = readSensorYaml(d / "cam0/sensor.yaml");
  const CameraCalibration c1 = readSensorYaml(d / "cam1/sensor.yaml");
  EXPECT_DOUBLE_EQ(c1.camera.fx, 457.587);
  EXPECT_DOUBLE_EQ(c1.camera.cy, 255.238);
  EXPECT_NEAR((c1.T_BS.translation() - c0.T_BS.translation()).norm(), 0.110, 0.001);
}

TEST(CalibrationIo, RealOpenCvYaml) {
  const fs::path p = test::sharedData() / "opencv/chessboard_stereo/left_intrinsics.yml";
  const CameraCalibration c = readCameraCalibration(p);
  EXPECT_EQ(c.format, CalibrationFormat::kOpenCvYaml);
  EXPECT_EQ(c.camera.width, 640);
  EXPECT_EQ(c.camera.height, 480);
  EXPECT_NEAR(c.camera.fx, 535.9157, 1e-4);
  EXPECT_NEAR(c.camera.fy, 535.9157, 1e-4);
  EXPECT_NEAR(c.camera.cx, 342.2832, 1e-4);
  EXPECT_NEAR(c.camera.cy, 235.5708, 1e-4);
  EXPECT_EQ(c.camera.model, DistortionModel::kRadTan);
  ASSERT_EQ(c.camera.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(c.camera.distortion[0], -2.6637260909660682e-01);
  EXPECT_DOUBLE_EQ(c.camera.distortion[4], 2.3839153080878486e-01);
  EXPECT_FALSE(c.has_T_BS);
}

TEST(CalibrationIo, OpenCvXmlMatchesYaml) {
  // The real YAML re-saved as XML by cv::FileStorage itself.
  const fs::path dir = test::scratchDir("calib_xml");
  const fs::path src = test::sharedData() / "opencv/chessboard_stereo/left_intrinsics.yml";
  cv::Mat K, D;
  int w = 0, h = 0;
  {
    cv::FileStorage in(src.string(), cv::FileStorage::READ);
    in["camera_matrix"] >> K;
    in["distortion_coefficients"] >> D;
    in["image_width"] >> w;
    in["image_height"] >> h;
  }
  {
    cv::FileStorage out((dir / "left.xml").string(), cv::FileStorage::WRITE);
    out << "image_width" << w << "image_height" << h << "camera_matrix" << K
        << "distortion_coefficients" << D;
  }
  const CameraCalibration x = readCameraCalibration(dir / "left.xml");
  const CameraCalibration y = readCameraCalibration(src);
  EXPECT_EQ(x.format, CalibrationFormat::kOpenCvXml);
  expectSameCalibration(x, y);
}

TEST(CalibrationIo, RosCameraInfo) {
  const fs::path dir = test::scratchDir("calib_ros");
  writeFile(dir / "left.yaml", R"(image_width: 1280
image_height: 720
camera_name: narrow_stereo/left
camera_matrix:
  rows: 3
  cols: 3
  data: [900.5, 0, 640.25, 0, 901.5, 360.75, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.3, 0.1, 0.001, 0.002, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [880, 0, 630, 0, 0, 880, 355, 0, 0, 0, 1, 0]
)");
  const CameraCalibration c = readCameraCalibration(dir / "left.yaml");
  EXPECT_EQ(c.format, CalibrationFormat::kRosCameraInfo);
  EXPECT_EQ(c.name, "narrow_stereo/left");
  EXPECT_EQ(c.camera.width, 1280);
  EXPECT_DOUBLE_EQ(c.camera.fy, 901.5);
  EXPECT_DOUBLE_EQ(c.camera.cy, 360.75);
  EXPECT_EQ(c.camera.model, DistortionModel::kRadTan);
  EXPECT_EQ(c.camera.distortion.size(), 5u);
  ASSERT_TRUE(c.projection.has_value());
  EXPECT_DOUBLE_EQ((*c.projection)(1, 2), 355.0);

  // rational_polynomial: the first five kept, dropped non-zero terms noted.
  writeFile(dir / "rational.yaml", R"(image_width: 640
image_height: 480
camera_name: r
camera_matrix: {rows: 3, cols: 3, data: [500, 0, 320, 0, 500, 240, 0, 0, 1]}
distortion_model: rational_polynomial
distortion_coefficients: {rows: 1, cols: 8, data: [0.1, 0.01, 0, 0, 0.001, 0.2, 0, 0]}
)");
  const CameraCalibration r = readCameraCalibration(dir / "rational.yaml");
  EXPECT_EQ(r.camera.distortion.size(), 5u);
  EXPECT_EQ(r.warnings.size(), 1u);

  writeFile(dir / "fisheye.yaml", R"(image_width: 640
image_height: 480
camera_name: f
camera_matrix: {rows: 3, cols: 3, data: [300, 0, 320, 0, 300, 240, 0, 0, 1]}
distortion_model: equidistant
distortion_coefficients: {rows: 1, cols: 4, data: [0.01, -0.002, 0.0003, 0]}
)");
  EXPECT_EQ(readCameraCalibration(dir / "fisheye.yaml").camera.model,
            DistortionModel::kEquidistant);
}

TEST(CalibrationIo, SensorYamlRoundTrip) {
  const fs::path dir = test::scratchDir("calib_sensor_rt");
  const CameraCalibration c = sampleCalibration();
  writeSensorYaml(dir / "sensor.yaml", c);
  const CameraCalibration back = readCameraCalibration(dir / "sensor.yaml");
  EXPECT_EQ(back.format, CalibrationFormat::kSensorYaml);
  expectSameCalibration(c, back);

  // Plain YAML (no "%YAML:1.0" directive) for PyYAML-based tools.
  writeSensorYaml(dir / "plain.yaml", c, /*opencv_directive=*/false);
  {
    std::ifstream in(dir / "plain.yaml");
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first.rfind("%YAML", 0), std::string::npos) << first;
  }
  expectSameCalibration(c, readSensorYaml(dir / "plain.yaml"));

  // Equidistant, and readable by cv::FileStorage as well.
  CameraCalibration f = c;
  f.camera.model = DistortionModel::kEquidistant;
  f.camera.distortion = {0.01, -0.002, 3e-4, -1e-5};
  writeSensorYaml(dir / "fisheye.yaml", f);
  expectSameCalibration(f, readSensorYaml(dir / "fisheye.yaml"));
  cv::FileStorage fsr((dir / "fisheye.yaml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(fsr.isOpened());
  EXPECT_EQ(static_cast<int>(fsr["resolution"][0]), 1296);
  EXPECT_DOUBLE_EQ(static_cast<double>(fsr["intrinsics"][0]), 1100.123456789);
  EXPECT_EQ(static_cast<std::string>(fsr["distortion_model"]), "equidistant");
}

TEST(CalibrationIo, SensorYamlWritesNoneAsZeroRadTan) {
  const fs::path dir = test::scratchDir("calib_sensor_none");
  CameraCalibration c = sampleCalibration();
  c.camera.model = DistortionModel::kNone;
  c.camera.distortion.clear();
  writeSensorYaml(dir / "sensor.yaml", c);
  const CameraCalibration back = readSensorYaml(dir / "sensor.yaml");
  EXPECT_EQ(back.camera.model, DistortionModel::kRadTan);
  EXPECT_EQ(back.camera.distortion, std::vector<double>(4, 0.0));
}

TEST(CalibrationIo, OpenCvYamlRoundTripAndFileStorage) {
  const fs::path dir = test::scratchDir("calib_opencv_rt");
  const CameraCalibration c = sampleCalibration();
  writeOpenCvYaml(dir / "cam.yml", c);
  const CameraCalibration back = readCameraCalibration(dir / "cam.yml");
  EXPECT_EQ(back.format, CalibrationFormat::kOpenCvYaml);
  expectSameCalibration(c, back);

  // What OpenCV itself reads from our file.
  cv::FileStorage fsr((dir / "cam.yml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(fsr.isOpened());
  cv::Mat K, D, T;
  fsr["camera_matrix"] >> K;
  fsr["distortion_coefficients"] >> D;
  fsr["T_BS"] >> T;
  EXPECT_EQ(static_cast<int>(fsr["image_width"]), 1296);
  EXPECT_EQ(static_cast<int>(fsr["image_height"]), 966);
  ASSERT_EQ(K.rows, 3);
  EXPECT_DOUBLE_EQ(K.at<double>(0, 0), c.camera.fx);
  EXPECT_DOUBLE_EQ(K.at<double>(1, 2), c.camera.cy);
  ASSERT_EQ(D.total(), 5u);
  EXPECT_DOUBLE_EQ(D.at<double>(4), 0.001);
  ASSERT_EQ(T.rows, 4);
  EXPECT_DOUBLE_EQ(T.at<double>(2, 3), 0.85);

  // Mono pinhole without T_BS.
  CameraCalibration p;
  p.camera.width = 320;
  p.camera.height = 240;
  p.camera.fx = p.camera.fy = 250.0;
  p.camera.cx = 160.0;
  p.camera.cy = 120.0;
  writeOpenCvYaml(dir / "pinhole.yml", p);
  expectSameCalibration(p, readOpenCvYaml(dir / "pinhole.yml"));
}

TEST(CalibrationIo, MountingPose) {
  // A level camera: optical axis along body x, camera x along body -y, camera y down.
  const SE3d level = cameraMountPose(0.0, 0.0, 1.65, 0.0, 0.0, 0.0);
  EXPECT_TRUE(level.rotation().isApprox(levelCameraRotation()));
  EXPECT_DOUBLE_EQ(level.translation().z(), 1.65);
  // Pitched down 90 deg: the optical axis is body -z.
  const SE3d down = cameraMountPose(0.0, 0.0, 0.8, kPi / 2, 0.0, 0.0);
  EXPECT_TRUE(
      (down.rotation() * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
  // A 10 deg pitch: the optical axis points down at 10 deg; rpy recovered.
  const SE3d tilt = cameraMountPose(0.0, 0.0, 1.0, deg2rad(10.0), deg2rad(-3.0), deg2rad(2.0));
  const Eigen::Vector3d rpy = cameraMountAngles(tilt);
  EXPECT_NEAR(rad2deg(rpy.x()), 2.0, 1e-9);
  EXPECT_NEAR(rad2deg(rpy.y()), 10.0, 1e-9);
  EXPECT_NEAR(rad2deg(rpy.z()), -3.0, 1e-9);
  const Eigen::Vector3d axis =
      cameraMountPose(0.0, 0.0, 1.0, deg2rad(10.0), 0.0, 0.0).rotation() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis.z(), -std::sin(deg2rad(10.0)), 1e-12);
}

TEST(CalibrationIo, MountingYaml) {
  const fs::path dir = test::scratchDir("calib_mounting");
  writeFile(dir / "m.yaml", "height_m: 1.65\npitch_deg: 1.0\nroll_deg: -0.75\n");
  const CameraMounting m = readCameraMounting(dir / "m.yaml");
  EXPECT_DOUBLE_EQ(m.height_m, 1.65);
  EXPECT_DOUBLE_EQ(m.pitch_deg, 1.0);
  EXPECT_DOUBLE_EQ(m.roll_deg, -0.75);
  writeFile(dir / "bad.yaml", "pitch_deg: 1.0\n");
  expectIoError([&] { readCameraMounting(dir / "bad.yaml"); }, {"bad.yaml", "height_m"});
  writeFile(dir / "neg.yaml", "height_m: -1\n");
  expectIoError([&] { readCameraMounting(dir / "neg.yaml"); }, {"neg.yaml:1", "positive"});
}

// ---- errors ----------------------------------------------------------------------------------

class CalibrationErrors : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::scratchDir("calib_errors"); }
  fs::path write(const std::string& name, const std::string& text) {
    writeFile(dir_ / name, text);
    return dir_ / name;
  }
  // kSensorYaml with one line replaced.
  fs::path sensorWith(const std::string& name, const std::string& from, const std::string& to) {
    std::string s = kSensorYaml;
    const std::size_t pos = s.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    s.replace(pos, from.size(), to);
    return write(name, s);
  }
  fs::path dir_;
};

TEST_F(CalibrationErrors, GoodSampleParses) {
  const CameraCalibration c = readCameraCalibration(write("good.yaml", kSensorYaml));
  EXPECT_DOUBLE_EQ(c.camera.fy, 501.0);
  EXPECT_DOUBLE_EQ(c.T_BS.translation().z(), 0.3);
}

TEST_F(CalibrationErrors, MissingFile) {
  expectIoError([&] { readCameraCalibration(dir_ / "nope.yaml"); }, {"nope.yaml", "not found"});
}

TEST_F(CalibrationErrors, MalformedYaml) {
  const fs::path p = write("broken.yaml", "resolution: [640, 480\nintrinsics: [1, 2, 3, 4]\n");
  try {
    readCameraCalibration(p);
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_EQ(e.file(), p.string());
    EXPECT_GT(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("malformed YAML"), std::string::npos) << e.what();
  }
}

TEST_F(CalibrationErrors, MissingKeys) {
  expectIoError(
      [&] { readCameraCalibration(sensorWith("nores.yaml", "resolution: [640, 480]\n", "")); },
      {"nores.yaml", "missing key 'resolution'"});
  expectIoError(
      [&] {
        readCameraCalibration(
            sensorWith("noint.yaml", "intrinsics: [500.0, 501.0, 320.5, 240.5]\n", ""));
      },
      {"noint.yaml", "'intrinsics'"});
  expectIoError([&] { readCameraCalibration(write("empty.yaml", "foo: 1\n")); },
                {"empty.yaml", "unrecognised calibration format"});
  expectIoError(
      [&] {
        readCameraCalibration(
            write("cvnosize.yml",
                  "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n"
                  "   dt: d\n   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"));
      },
      {"cvnosize.yml", "image_width"});
}

TEST_F(CalibrationErrors, BadFocalLength) {
  expectIoError(
      [&] { readCameraCalibration(sensorWith("nan.yaml", "500.0, 501.0", ".nan, 501.0")); },
      {"nan.yaml:14", "intrinsics", "finite"});
  expectIoError(
      [&] { readCameraCalibration(sensorWith("neg.yaml", "500.0, 501.0", "-500.0, 501.0")); },
      {"neg.yaml:14", "intrinsics", "positive"});
  expectIoError(
      [&] { readCameraCalibration(sensorWith("text.yaml", "500.0, 501.0", "abc, 501.0")); },
      {"text.yaml:14", "intrinsics[0]", "number"});
  // Finite and positive, but no lens's: refused, naming the file and why.
  expectIoError(
      [&] { readCameraCalibration(sensorWith("huge.yaml", "500.0, 501.0", "1e300, 501.0")); },
      {"huge.yaml", "invalid camera", "exceed 10000 x the image's larger side"});
  expectIoError(
      [&] { readCameraCalibration(sensorWith("far.yaml", "320.5, 240.5", "1e9, 240.5")); },
      {"far.yaml", "invalid camera", "principal point"});
}

TEST_F(CalibrationErrors, WrongCoefficientCount) {
  expectIoError(
      [&] {
        readCameraCalibration(
            sensorWith("k3.yaml", "[-0.1, 0.01, 0.001, -0.002]", "[-0.1, 0.01, 0.001]"));
      },
      {"k3.yaml:16", "distortion_coefficients", "4 or 5", "got 3"});
  expectIoError(
      [&] {
        const fs::path p =
            sensorWith("eq5.yaml", "distortion_model: radtan", "distortion_model: equidistant");
        std::string s = kSensorYaml;
        s.replace(s.find("distortion_model: radtan"), 24, "distortion_model: equidistant");
        s.replace(s.find("-0.002]"), 7, "-0.002, 0.1]");
        writeFile(p, s);
        readCameraCalibration(p);
      },
      {"eq5.yaml:16", "equidistant", "needs 4", "got 5"});
  expectIoError(
      [&] {
        readCameraCalibration(
            sensorWith("model.yaml", "distortion_model: radtan", "distortion_model: mystery"));
      },
      {"model.yaml:15", "unknown distortion model 'mystery'"});
  expectIoError([&] { readCameraCalibration(sensorWith("intr3.yaml", ", 240.5]", "]")); },
                {"intr3.yaml:14", "intrinsics", "4 values"});
}

TEST_F(CalibrationErrors, BadTBS) {
  expectIoError(
      [&] { readCameraCalibration(sensorWith("rot.yaml", "[1, 0, 0, 0.1", "[2, 0, 0, 0.1")); },
      {"rot.yaml:5", "T_BS", "rotation"});
  expectIoError(
      [&] { readCameraCalibration(sensorWith("refl.yaml", "0, 0, 1, 0.3", "0, 0, -1, 0.3")); },
      {"refl.yaml", "T_BS", "proper rotation"});
  expectIoError(
      [&] {
        readCameraCalibration(
            sensorWith("short.yaml", "         0, 0, 0, 1]", "         0, 0, 0]"));
      },
      {"short.yaml", "T_BS", "needs 16 values"});
  expectIoError(
      [&] { readCameraCalibration(sensorWith("row.yaml", "0, 0, 0, 1]", "0, 0, 0.5, 1]")); },
      {"row.yaml", "last row"});
}

TEST_F(CalibrationErrors, BadResolution) {
  expectIoError([&] { readCameraCalibration(sensorWith("res0.yaml", "[640, 480]", "[0, 480]")); },
                {"res0.yaml:12", "resolution", "positive"});
  expectIoError([&] { readCameraCalibration(sensorWith("res1.yaml", "[640, 480]", "[640]")); },
                {"res1.yaml:12", "[width, height]"});
}

TEST_F(CalibrationErrors, OpenCvSkewAndXml) {
  expectIoError(
      [&] {
        readCameraCalibration(
            write("skew.yml",
                  "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                  "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                  "   data: [ 500., 2., 320., 0., 500., 240., 0., 0., 1. ]\n"));
      },
      {"skew.yml:5", "camera_matrix", "skew"});
  expectIoError(
      [&] {
        readCameraCalibration(
            write("broken.xml", "<?xml version=\"1.0\"?>\n<opencv_storage>\n<a>"));
      },
      {"broken.xml"});
  expectIoError(
      [&] {
        readCameraCalibration(write("nok.xml",
                                    "<?xml version=\"1.0\"?>\n<opencv_storage>\n"
                                    "<image_width>640</image_width></opencv_storage>\n"));
      },
      {"nok.xml", "camera_matrix"});
}

TEST_F(CalibrationErrors, WriterRejectsInvalidCamera) {
  CameraCalibration c;  // zero size, zero focal length
  EXPECT_THROW(writeSensorYaml(dir_ / "x.yaml", c), InvalidArgument);
  CameraCalibration good = sampleCalibration();
  expectIoError([&] { writeSensorYaml(dir_ / "no_such_dir" / "x.yaml", good); }, {"no_such_dir"});
}

}  // namespace
}  // namespace agrivo
