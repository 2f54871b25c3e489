// KITTI odometry layout (dataset/sequences/NN/):
//   image_0/000000.png ...   left gray camera (rectified)
//   image_1/000000.png ...   right gray camera (optional)
//   calib.txt                "P0: 12 values" ... "P3: ...", optional "Tr: ..." (velodyne)
//   times.txt                one time in seconds per frame
// Ground truth, when present: dataset/poses/NN.txt (or poses.txt beside the images).
// KITTI does not give the camera's height and tilt over the road: they come from the
// options or from kitti_extrinsics.yaml (height_m, pitch_deg, roll_deg).

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "agrivo/core/error.h"
#include "agrivo/io/sequence_detail.h"
#include "agrivo/io/trajectory_io.h"

namespace agrivo::detail {
namespace fs = std::filesystem;

namespace {

using Projection = Eigen::Matrix<double, 3, 4>;

std::map<std::string, Projection> readKittiCalib(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw IoError(file.string(), 0, "cannot open file for reading");
  std::map<std::string, Projection> out;
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string_view s = trim(raw);
    if (s.empty() || s.front() == '#') continue;
    const std::size_t colon = s.find(':');
    if (colon == std::string_view::npos)
      throw IoError(file.string(), line, "expected 'KEY: values', got '" + std::string(s) + "'");
    const std::string key(trim(s.substr(0, colon)));
    std::istringstream vs{std::string(s.substr(colon + 1))};
    std::vector<double> v;
    std::string tok;
    while (vs >> tok) {
      try {
        std::size_t used = 0;
        const double x = std::stod(tok, &used);
        if (used != tok.size() || !std::isfinite(x)) throw std::invalid_argument(tok);
        v.push_back(x);
      } catch (const std::exception&) {
        throw IoError(file.string(), line, "key '" + key + "': '" + tok + "' is not a number");
      }
    }
    if (v.size() != 12)
      throw IoError(file.string(), line,
                    "key '" + key + "': expected 12 values (3x4), got " + std::to_string(v.size()));
    Projection P;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) P(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
    out[key] = P;
  }
  return out;
}

// KITTI's times.txt: one time in seconds per line (readTimesFile), at least one frame.
std::vector<TimeNs> readKittiTimes(const fs::path& file) {
  std::vector<TimeNs> t = readTimesFile(file);
  if (t.empty()) throw IoError(file.string(), 0, "no frames listed");
  return t;
}

CameraCalibration cameraFromProjection(const Projection& P, int width, int height,
                                       const std::string& name, const fs::path& calib_file) {
  CameraCalibration c;
  c.name = name;
  c.camera.width = width;
  c.camera.height = height;
  c.camera.fx = P(0, 0);
  c.camera.fy = P(1, 1);
  c.camera.cx = P(0, 2);
  c.camera.cy = P(1, 2);
  c.camera.model = DistortionModel::kNone;  // KITTI images are rectified
  c.projection = P;
  c.source = calib_file;
  c.format = CalibrationFormat::kKittiCalib;
  std::string why;
  if (!c.camera.isValid(&why))
    throw IoError(calib_file.string(), 0, name + ": invalid camera: " + why);
  return c;
}

// Optical centre of a rectified camera in the rectified cam0 frame: P = K [I | t], C = -t.
Eigen::Vector3d opticalCentre(const Projection& P) {
  const Eigen::Matrix3d K = P.leftCols<3>();
  return -(K.inverse() * P.col(3));
}

}  // namespace

std::unique_ptr<Sequence> openKitti(const fs::path& path, const SequenceOptions& o) {
  std::error_code ec;
  SequenceInfo info;
  info.kind = SequenceKind::kKitti;
  info.root = path;

  const fs::path calib_file = path / "calib.txt";
  const std::vector<TimeNs> stamps = readKittiTimes(path / "times.txt");
  const bool stereo = o.stereo && o.calib.empty() && fs::is_directory(path / "image_1", ec);

  std::vector<FileEntry> entries;
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06zu.png", i);
    FileEntry e;
    e.t_ns = stamps[i];
    e.left = path / "image_0" / name;
    if (stereo) e.right = path / "image_1" / name;
    entries.push_back(std::move(e));
  }
  info.frame_count = entries.size();
  summariseStamps(stamps, &info);

  if (!o.calib.empty()) info.cameras.push_back(readCameraCalibration(o.calib));
  if (!info.cameras.empty()) {
    info.width = info.cameras[0].camera.width;
    info.height = info.cameras[0].camera.height;
  }
  checkEntries(entries, &info);  // takes the image size when there is no calibration yet
  if (info.width <= 0) throw IoError((path / "image_0").string(), 0, "no readable image");

  if (info.cameras.empty()) {
    if (!fs::is_regular_file(calib_file, ec))
      throw IoError(calib_file.string(), 0, "missing KITTI calibration (give a calibration file)");
    const std::map<std::string, Projection> P = readKittiCalib(calib_file);
    const auto p0 = P.find("P0");
    if (p0 == P.end()) throw IoError(calib_file.string(), 0, "missing key 'P0'");
    info.cameras.push_back(
        cameraFromProjection(p0->second, info.width, info.height, "image_0", calib_file));

    // Mounting: options override the YAML; the YAML is given or found beside calib.txt.
    std::optional<CameraMounting> mount;
    fs::path yaml = o.kitti_extrinsics;
    if (yaml.empty() && fs::is_regular_file(path / "kitti_extrinsics.yaml", ec))
      yaml = path / "kitti_extrinsics.yaml";
    if (!yaml.empty()) mount = readCameraMounting(yaml);
    if (o.camera_height_m) {
      if (!mount) mount = CameraMounting{};
      mount->height_m = *o.camera_height_m;
    }
    if (mount) {
      if (o.camera_pitch_deg) mount->pitch_deg = *o.camera_pitch_deg;
      if (o.camera_roll_deg) mount->roll_deg = *o.camera_roll_deg;
      info.cameras[0].T_BS = cameraPoseFromMounting(*mount);
      info.cameras[0].has_T_BS = true;
      info.cameras[0].ground_referenced = true;
    } else {
      info.cameras[0].T_BS = cameraMountPose(0.0, 0.0, 0.0, 0.0);
      info.warnings.push_back(
          "camera height and pitch over the road are unknown (KITTI does not give them): use "
          "kitti_extrinsics.yaml (height_m, pitch_deg, roll_deg) or the options");
    }

    if (stereo) {
      const auto p1 = P.find("P1");
      if (p1 == P.end()) throw IoError(calib_file.string(), 0, "missing key 'P1' for image_1");
      CameraCalibration right =
          cameraFromProjection(p1->second, info.width, info.height, "image_1", calib_file);
      const Eigen::Vector3d c_0_1 = opticalCentre(p1->second) - opticalCentre(p0->second);
      right.T_BS = info.cameras[0].T_BS * SE3d(Eigen::Matrix3d::Identity(), c_0_1);
      right.has_T_BS = info.cameras[0].has_T_BS;
      right.ground_referenced = info.cameras[0].ground_referenced;
      info.cameras.push_back(std::move(right));
    }
  }
  for (CameraCalibration& c : info.cameras)
    if (c.rate_hz <= 0.0) c.rate_hz = info.rate_hz;

  const fs::path gt = firstExisting(
      {path.parent_path().parent_path() / "poses" / (path.filename().string() + ".txt"),
       path / "poses.txt"});
  info.ground_truth_path = gt;
  info.has_ground_truth = !gt.empty();

  auto decoder = makeFileDecoder(std::move(entries), info.width, info.height, o.check_image_size);
  return std::make_unique<Sequence>(std::move(info), std::move(decoder), o.prefetch);
}

}  // namespace agrivo::detail
