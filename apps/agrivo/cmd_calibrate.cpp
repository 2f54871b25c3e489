// agrivo calibrate intrinsics|stereo|ground: camera intrinsics from board images, a stereo
// rig's relative pose, and the camera's pose over the ground (docs/calibration.md).
// Reports go to stdout, warnings to stderr; an untrustworthy calibration is not written
// unless --force is given (exit 1 otherwise).

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "agrivo/calib/board.h"
#include "agrivo/calib/drive.h"
#include "agrivo/calib/ground.h"
#include "agrivo/calib/ground_pair.h"
#include "agrivo/calib/intrinsics.h"
#include "agrivo/calib/stereo.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/calibration_io.h"
#include "agrivo/io/calibration_report.h"
#include "agrivo/io/files.h"
#include "agrivo/io/sequence.h"
#include "agrivo/io/trajectory_io.h"
#include "commands.h"

namespace agrivo::cli {
namespace {

namespace fs = std::filesystem;
using namespace agrivo::calib;

// ---- shared board options ----

struct BoardArgs {
  std::string size = "9x6";
  double square = 0.025;
  std::string pattern = "chessboard";
  double marker = 0.0;
  int dictionary = 0;
  bool subpix_auto = false;
  double subpix_eps = 0.1;
  int subpix_window = 11;
};

void addBoardOptions(CLI::App* cmd, BoardArgs& b, bool subpix_auto_default) {
  b.subpix_auto = subpix_auto_default;
  cmd->add_option("--board", b.size,
                  "board size COLSxROWS: inner corners of a chessboard (9x6 for 10x7 squares), circles of a "
                  "grid, squares of a ChArUco board")
      ->capture_default_str();
  cmd->add_option("--square", b.square, "square edge / grid pitch (m; the unit of every length written)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  std::string patterns = "chessboard, circles (symmetric grid), acircles (asymmetric grid)";
  patterns += charucoAvailable() ? ", charuco" : " (charuco: not in this build, OpenCV's aruco module is missing)";
  cmd->add_option("--pattern", b.pattern, patterns)
      ->check(CLI::IsMember({"chessboard", "circles", "acircles", "charuco"}))
      ->capture_default_str();
  cmd->add_option("--marker", b.marker, "ChArUco marker edge (m)");
  cmd->add_option("--dictionary", b.dictionary, "ChArUco aruco dictionary id (0 = DICT_4X4_50)")
      ->capture_default_str();
  cmd->add_option("--subpix-window", b.subpix_window, "cornerSubPix half window (px; OpenCV's sample: 11)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--subpix-eps", b.subpix_eps,
                  "cornerSubPix stop criterion (px; 0.1 as the sample behind OpenCV's stored results)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  if (subpix_auto_default)
    cmd->add_flag("!--no-subpix-auto", b.subpix_auto,
                  "keep the sub-pixel window fixed even where it reaches the next corner (small boards)");
  else
    cmd->add_flag("--subpix-auto", b.subpix_auto,
                  "shrink the sub-pixel window to 0.4 x the corner spacing (small or distant boards)");
}

BoardSpec toSpec(const BoardArgs& b) {
  BoardSpec s;
  std::pair<int, int> size;
  try {
    size = BoardSpec::parseSize(b.size);
  } catch (const InvalidArgument& e) {
    throw CLI::ValidationError("--board", e.what());
  }
  const auto [c, r] = size;
  s.cols = c;
  s.rows = r;
  s.square_m = b.square;
  s.type = *boardTypeFromString(b.pattern);
  s.marker_m = b.marker;
  s.dictionary = b.dictionary;
  std::string why;
  if (!s.isValid(&why)) throw CLI::ValidationError("--board/--square", why);
  if (s.type == BoardType::kCharuco && !charucoAvailable())
    throw InvalidArgument("--pattern charuco: this build has no OpenCV aruco module (opencv_contrib)");
  return s;
}

DetectionOptions toDetection(const BoardArgs& b) {
  DetectionOptions d;
  d.subpix_half_window = b.subpix_window;
  d.subpix_epsilon = b.subpix_eps;
  d.subpix_limit_to_spacing = b.subpix_auto;
  return d;
}

// ---- detection of a set of images ----

struct DetectedSet {
  std::vector<fs::path> files;
  std::vector<BoardDetection> detections;  // one per file
  int width = 0, height = 0;
  int found = 0;
};

DetectedSet detectSet(const std::string& images, const BoardSpec& spec, const DetectionOptions& dopt,
                      const std::string& what) {
  DetectedSet s;
  s.files = listImageFiles(images);
  for (const fs::path& f : s.files) {
    const cv::Mat g = readGrayImage(f);
    BoardDetection d;
    if (s.width == 0) {
      s.width = g.cols;
      s.height = g.rows;
    }
    if (g.cols != s.width || g.rows != s.height) {
      d.message = fmt::format("image is {}x{}, the first one {}x{}: not used", g.cols, g.rows, s.width, s.height);
    } else {
      d = detectBoard(ImageViewU8(g.data, g.cols, g.rows, static_cast<std::ptrdiff_t>(g.step)), spec, dopt);
    }
    if (d.found) {
      ++s.found;
      if (d.subpix_window_too_large)
        std::cerr << fmt::format(
            "agrivo: warning: {}: corners only {:.1f} px apart: the sub-pixel window ({} px) reaches the next "
            "corner; consider --subpix-auto\n",
            f.filename().string(), d.min_spacing_px, d.subpix_half_window);
    }
    s.detections.push_back(std::move(d));
  }
  fmt::print("{}: {} image(s) from {}, board {}x{} {} found in {}\n", what, s.files.size(), images, spec.cols,
             spec.rows, toString(spec.type), s.found);
  if (s.found == 0)
    throw Error(fmt::format(
        "the {}x{} {} was found in none of the {} image(s) of {}: check --board (COLSxROWS of inner corners, e.g. 9x6 "
        "for a board of 10x7 squares) and --pattern",
        spec.cols, spec.rows, toString(spec.type), s.files.size(), images));
  return s;
}

std::vector<CalibrationView> viewsOf(const DetectedSet& s) {
  std::vector<CalibrationView> v;
  for (std::size_t k = 0; k < s.files.size(); ++k)
    if (s.detections[k].found) v.push_back(makeView(s.files[k].filename().string(), s.detections[k]));
  return v;
}

// ---- printing ----

std::string joinNumbers(const std::vector<double>& v) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += fmt::format("{}{:.6g}", k ? ", " : "", v[k]);
  return s;
}

void printCoverage(const CoverageReport& c) {
  fmt::print("  coverage: points in {:.0f} % of the {}x{} image cells, out to {:.0f} % of the corner radius\n",
             100.0 * c.fraction, c.cols, c.rows, 100.0 * c.radial_extent);
  for (int j = 0; j < c.rows; ++j) {
    std::string line = "    ";
    for (int i = 0; i < c.cols; ++i) {
      const int n = c.counts[static_cast<std::size_t>(j * c.cols + i)];
      line += n == 0 ? " ." : n < 10 ? " +" : " #";
    }
    fmt::print("{}\n", line);
  }
  fmt::print("    (. no point, + 1-9 points, # 10 or more)\n");
}

void printIntrinsics(const std::string& title, const DetectedSet& set, const IntrinsicsResult& r, bool per_view) {
  fmt::print("{}\n", title);
  if (per_view) {
    std::size_t vi = 0;
    for (std::size_t k = 0; k < set.files.size(); ++k) {
      const std::string name = set.files[k].filename().string();
      const BoardDetection& d = set.detections[k];
      if (!d.found) {
        fmt::print("  {:<24} no board: {}\n", name, d.message);
        continue;
      }
      const ViewReport& v = r.views[vi++];
      if (v.used)
        fmt::print("  {:<24} {:>3} points  RMS {:.3f} px  max {:.3f} px\n", name, d.image_points.size(), v.rms_px,
                   v.max_px);
      else
        fmt::print("  {:<24} {:>3} points  REJECTED: {}\n", name, d.image_points.size(), v.rejected_because);
    }
  }
  if (!r.ok) {
    fmt::print("  no calibration: {}\n", r.problems.empty() ? "" : r.problems.front());
    return;
  }
  const Camera& c = r.camera;
  fmt::print("  model {}  fx {:.4f}  fy {:.4f}  cx {:.4f}  cy {:.4f}  ({}x{})\n", toString(c.model), c.fx, c.fy, c.cx,
             c.cy, c.width, c.height);
  fmt::print("  distortion [{}]\n", joinNumbers(c.distortion));
  if (r.intrinsics_std.size() >= 4 && r.intrinsics_std[0] == 0.0 && c.fx == c.fy)
    fmt::print("  std dev    fx = fy {:.3f}  cx {:.3f}  cy {:.3f} px\n", r.intrinsics_std[1], r.intrinsics_std[2],
               r.intrinsics_std[3]);
  else if (r.intrinsics_std.size() >= 4)
    fmt::print("  std dev    fx {:.3f}  fy {:.3f}  cx {:.3f}  cy {:.3f} px\n", r.intrinsics_std[0], r.intrinsics_std[1],
               r.intrinsics_std[2], r.intrinsics_std[3]);
  fmt::print("  reprojection RMS {:.4f} px over {} view(s)\n", r.rms_px, r.views_used);
  printCoverage(r.coverage);
}

void printVerdict(bool trustworthy, const std::vector<std::string>& problems) {
  if (trustworthy) {
    fmt::print("verdict: trustworthy\n");
    return;
  }
  fmt::print("verdict: NOT trustworthy\n");
  for (const auto& p : problems) fmt::print("  - {}\n", p);
}

// Refuses to write an untrustworthy result unless forced (exit 1 with a message).
bool mayWrite(bool trustworthy, const std::vector<std::string>& problems, bool force, Context& ctx) {
  if (trustworthy) return true;
  std::string why = problems.empty() ? "limits exceeded" : problems.front();
  if (force) {
    std::cerr << "agrivo: warning: writing a calibration that is not trustworthy (--force): " << why << "\n";
    return true;
  }
  std::cerr << "agrivo: error: the calibration is not trustworthy (" << why
            << "); nothing written. Fix the input or use --force to write it anyway.\n";
  ctx.exit_code = 1;
  return false;
}

void writeBoth(const fs::path& sensor_yaml, const std::string& opencv_yaml, const CameraCalibration& calib) {
  if (sensor_yaml.has_parent_path()) createFolders(sensor_yaml.parent_path());
  writeSensorYaml(sensor_yaml, calib);
  fs::path ocv = opencv_yaml.empty() ? fs::path(sensor_yaml).replace_extension(".opencv.yml") : fs::path(opencv_yaml);
  writeOpenCvYaml(ocv, calib);
  fmt::print("wrote {} and {}\n", sensor_yaml.string(), ocv.string());
}

IntrinsicsOptions intrinsicsOptions(const std::string& model, bool fix_aspect, bool zero_tangent, bool fix_k3,
                                    double max_view_error) {
  IntrinsicsOptions o;
  o.model = model == "fisheye" ? DistortionModel::kEquidistant : DistortionModel::kRadTan;
  o.fix_aspect_ratio = fix_aspect && o.model != DistortionModel::kEquidistant;
  o.zero_tangent = zero_tangent;
  o.fix_k3 = fix_k3;
  o.max_view_rms_px = max_view_error;
  return o;
}

// ---- intrinsics ----

struct IntrinsicsArgs {
  std::string images;
  BoardArgs board;
  std::string model = "radtan";
  bool fix_aspect = false;
  bool zero_tangent = false;
  bool fix_k3 = false;
  double max_view_error = 2.0;
  std::string out;
  std::string opencv_out;
  std::string name = "cam0";
  double rate_hz = 0.0;
  bool force = false;
};

void runIntrinsics(const IntrinsicsArgs& a, Context& ctx) {
  const BoardSpec spec = toSpec(a.board);
  const DetectedSet set = detectSet(a.images, spec, toDetection(a.board), "images");
  const auto views = viewsOf(set);
  const IntrinsicsOptions o = intrinsicsOptions(a.model, a.fix_aspect, a.zero_tangent, a.fix_k3, a.max_view_error);
  const IntrinsicsResult r = calibrateIntrinsics(views, set.width, set.height, o);
  printIntrinsics(fmt::format("\n{} model{}:", a.model == "fisheye" ? "fisheye (equidistant)" : "radial-tangential",
                              o.fix_aspect_ratio ? " (fixed aspect ratio)" : ""),
                  set, r, true);
  // The other model, for comparison.
  IntrinsicsOptions other = intrinsicsOptions(a.model == "fisheye" ? "radtan" : "fisheye", a.fix_aspect,
                                              a.zero_tangent, a.fix_k3, a.max_view_error);
  const IntrinsicsResult ro = calibrateIntrinsics(views, set.width, set.height, other);
  if (ro.ok)
    fmt::print("\nfor comparison, the {} model: RMS {:.4f} px (fx {:.3f} fy {:.3f} cx {:.3f} cy {:.3f}); not written\n",
               a.model == "fisheye" ? "radial-tangential" : "fisheye", ro.rms_px, ro.camera.fx, ro.camera.fy,
               ro.camera.cx, ro.camera.cy);
  else
    fmt::print("\nfor comparison, the {} model: failed ({})\n", a.model == "fisheye" ? "radial-tangential" : "fisheye",
               ro.problems.empty() ? "" : ro.problems.front());
  fmt::print("\n");
  printVerdict(r.trustworthy, r.problems);
  if (!r.ok) {
    std::cerr << "agrivo: error: no calibration: " << (r.problems.empty() ? "" : r.problems.front()) << "\n";
    ctx.exit_code = 1;
    return;
  }
  if (!mayWrite(r.trustworthy, r.problems, a.force, ctx)) return;
  CameraCalibration calib;
  calib.name = a.name;
  calib.camera = r.camera;
  calib.rate_hz = a.rate_hz;
  writeBoth(a.out, a.opencv_out, calib);
  ctx.exit_code = 0;
}

// ---- stereo ----

struct StereoArgs {
  std::string left, right;
  BoardArgs board;
  std::string model = "radtan";
  bool fix_aspect = false;
  bool zero_tangent = false;
  bool fix_k3 = false;
  double max_view_error = 2.0;
  bool refine = false;
  std::string out_dir;
  std::string cam0_pose;
  double rate_hz = 0.0;
  bool force = false;
};

void runStereo(const StereoArgs& a, Context& ctx) {
  const BoardSpec spec = toSpec(a.board);
  const DetectionOptions dopt = toDetection(a.board);
  const DetectedSet L = detectSet(a.left, spec, dopt, "left images");
  const DetectedSet R = detectSet(a.right, spec, dopt, "right images");
  if (L.files.size() != R.files.size())
    throw Error(fmt::format("{} left but {} right images: pairs are formed in name order, so both sets must have "
                            "the same number of images",
                            L.files.size(), R.files.size()));
  if (L.width != R.width || L.height != R.height)
    throw Error(fmt::format("left images are {}x{}, right ones {}x{}", L.width, L.height, R.width, R.height));
  std::vector<StereoPair> pairs;
  for (std::size_t k = 0; k < L.files.size(); ++k) {
    StereoPair p;
    p.left = L.detections[k].found ? makeView(L.files[k].filename().string(), L.detections[k])
                                   : CalibrationView{L.files[k].filename().string(), {}, {}};
    p.right = R.detections[k].found ? makeView(R.files[k].filename().string(), R.detections[k])
                                    : CalibrationView{R.files[k].filename().string(), {}, {}};
    if (!L.detections[k].found || !R.detections[k].found)
      fmt::print("  pair {} / {}: board not found in {}; pair not used\n", p.left.label, p.right.label,
                 !L.detections[k].found ? "the left image" : "the right image");
    pairs.push_back(std::move(p));
  }
  StereoOptions o;
  o.intrinsics = intrinsicsOptions(a.model, a.fix_aspect, a.zero_tangent, a.fix_k3, a.max_view_error);
  o.refine_intrinsics = a.refine;
  const StereoResult r = calibrateStereo(pairs, L.width, L.height, o);
  printIntrinsics("\nleft camera (cam0):", L, r.left, true);
  printIntrinsics("\nright camera (cam1):", R, r.right, true);
  if (!r.ok) {
    fmt::print("\n");
    printVerdict(false, r.problems);
    std::cerr << "agrivo: error: no stereo calibration: " << (r.problems.empty() ? "" : r.problems.front()) << "\n";
    ctx.exit_code = 1;
    return;
  }
  const Eigen::Vector3d t = r.T_S0_S1.translation();
  fmt::print("\nstereo ({} pairs{}):\n", r.pairs_used, a.refine ? ", intrinsics refined jointly" : ", intrinsics fixed");
  fmt::print("  right camera in the left frame: t = ({:.6f}, {:.6f}, {:.6f}), rotation {:.4f} deg\n", t.x(), t.y(),
             t.z(), rad2deg(r.T_S0_S1.rotationAngle()));
  fmt::print("  baseline {:.6f} (units of --square)\n", r.baseline_m);
  if (!r.subset_baselines_m.empty())
    fmt::print("  baseline over leave-one-pair-out subsets: spread {:.6f} ({:.3f} %), jackknife std {:.6f}\n",
               r.baseline_spread_m, 100.0 * r.baseline_spread_m / r.baseline_m, r.baseline_std_m);
  fmt::print("  RMS {:.4f} px; epipolar error RMS {:.4f} px, max {:.4f} px\n", r.rms_px, r.epipolar_rms_px,
             r.epipolar_max_px);
  fmt::print("  rectified row error RMS {:.4f} px, max {:.4f} px; per pair (RMS / max):\n", r.row_error_rms_px,
             r.row_error_max_px);
  for (std::size_t k = 0; k < r.pair_labels.size(); ++k)
    fmt::print("    {:<24} {:.3f} / {:.3f} px\n", r.pair_labels[k], r.pair_row_error_rms_px[k],
               r.pair_row_error_max_px[k]);
  fmt::print("\n");
  printVerdict(r.trustworthy, r.problems);
  if (!mayWrite(r.trustworthy, r.problems, a.force, ctx)) return;
  SE3d T_B_S0;
  bool ground = false;
  if (!a.cam0_pose.empty()) {
    const CameraCalibration c = readCameraCalibration(a.cam0_pose);
    if (!c.has_T_BS) throw Error(a.cam0_pose + ": has no T_BS for cam0");
    T_B_S0 = c.T_BS;
    ground = c.ground_referenced;
  }
  const StereoRig rig = r.rig(T_B_S0);
  CameraCalibration c0, c1;
  c0.name = "cam0";
  c1.name = "cam1";
  c0.camera = rig.cam0;
  c1.camera = rig.cam1;
  c0.T_BS = rig.T_B_S0;
  c1.T_BS = rig.T_B_S1;
  c0.has_T_BS = c1.has_T_BS = true;
  c0.ground_referenced = c1.ground_referenced = ground;
  c0.rate_hz = c1.rate_hz = a.rate_hz;
  writeBoth(fs::path(a.out_dir) / "cam0" / "sensor.yaml", "", c0);
  writeBoth(fs::path(a.out_dir) / "cam1" / "sensor.yaml", "", c1);
  if (a.cam0_pose.empty())
    fmt::print("(body frame = cam0's frame: give --cam0-pose with cam0's T_BS on the vehicle to place the rig)\n");
  ctx.exit_code = 0;
}

// ---- ground ----

struct GroundArgs {
  std::string camera;
  std::string camera1;
  // board method
  std::string images;
  BoardArgs board;
  std::vector<std::string> board_poses;
  // stereo method
  std::string left, right;
  // drive method
  std::string drive;
  double distance = 0.0;
  bool distance_given = false;  // --distance was on the command line (0 is a bad value, not a missing one)
  double distance_std = 0.005;
  std::string preset = "default";
  bool no_yaw = false;
  // pair method
  std::vector<std::string> pair;  // IMG0 IMG1
  std::string poses;              // trajectory file of the camera's poses
  std::string pose_rows;          // "I,J"
  std::string camera_motion;      // X,Y,Z,ROLL_DEG,PITCH_DEG,YAW_DEG: camera 1 in camera 0
  double nominal_height = 0.0;
  double max_range = 20.0;
  double half_width = 4.0;
  std::string out;
  bool force = false;
};

// Comma-separated numbers for an option: between min_count and max_count of them, each finite.
std::vector<double> parseNumbers(const std::string& text, const std::string& option, const std::string& form,
                                 std::size_t min_count, std::size_t max_count) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t n = 0;
      v.push_back(std::stod(item, &n));
      if (n != item.size()) throw std::invalid_argument(item);
    } catch (const std::logic_error&) {
      throw CLI::ValidationError(option, fmt::format("\"{}\" is not {}", text, form));
    }
    if (!std::isfinite(v.back()))
      throw CLI::ValidationError(option, fmt::format("\"{}\": '{}' is not a finite number", text, item));
  }
  if (v.size() < min_count || v.size() > max_count)
    throw CLI::ValidationError(option, fmt::format("\"{}\" is not {}", text, form));
  return v;
}

SE3d parseBoardPose(const std::string& text) {
  const std::vector<double> v = parseNumbers(text, "--board-pose", "X,Y,YAW_DEG[,Z] (metres, degrees)", 3, 4);
  return boardOnGround(v[0], v[1], deg2rad(v[2]), v.size() == 4 ? v[3] : 0.0);
}

void printMount(const std::string& title, const MountReport& m, const Eigen::Vector4d* std_dev) {
  fmt::print("{}\n", title);
  if (std_dev) {
    fmt::print("  height      {:.2f} mm  (std {:.2f} mm)\n", 1e3 * m.height_m, 1e3 * (*std_dev)(0));
    fmt::print("  pitch down  {:.3f} deg (std {:.3f} deg)\n", rad2deg(m.pitch_down_rad), rad2deg((*std_dev)(1)));
    fmt::print("  roll        {:.3f} deg (std {:.3f} deg)\n", rad2deg(m.roll_rad), rad2deg((*std_dev)(2)));
    fmt::print("  yaw         {:.3f} deg (std {:.3f} deg)\n", rad2deg(m.yaw_rad), rad2deg((*std_dev)(3)));
  } else {
    fmt::print("  height      {:.2f} mm\n  pitch down  {:.3f} deg\n  roll        {:.3f} deg\n  yaw         {:.3f} deg\n",
               1e3 * m.height_m, rad2deg(m.pitch_down_rad), rad2deg(m.roll_rad), rad2deg(m.yaw_rad));
  }
  fmt::print("  x, y        {:.2f}, {:.2f} mm;  optical axis {:.3f} deg from straight down\n", 1e3 * m.x_m, 1e3 * m.y_m,
             rad2deg(m.tilt_from_down_rad));
}

void printChange(const CameraCalibration& in, const SE3d& T_new) {
  if (!in.has_T_BS) return;
  const MountReport a = mountReport(in.T_BS), b = mountReport(T_new);
  fmt::print("  change from {}: height {:+.2f} mm, pitch {:+.3f} deg, roll {:+.3f} deg, yaw {:+.3f} deg, rotation "
             "{:.3f} deg\n",
             in.source.filename().string(), 1e3 * (b.height_m - a.height_m),
             rad2deg(b.pitch_down_rad - a.pitch_down_rad), rad2deg(normalizeAngle(b.roll_rad - a.roll_rad)),
             rad2deg(normalizeAngle(b.yaw_rad - a.yaw_rad)), rad2deg((in.T_BS.inverse() * T_new).rotationAngle()));
}

void writeGround(const std::string& out, CameraCalibration calib, const SE3d& T_BS) {
  calib.T_BS = T_BS;
  calib.has_T_BS = true;
  calib.ground_referenced = true;
  writeBoth(out, "", calib);
}

void runGroundBoard(const GroundArgs& a, const CameraCalibration& cam, Context& ctx) {
  const BoardSpec spec = toSpec(a.board);
  // The poses are checked before the images are searched for the board.
  std::vector<SE3d> poses;
  for (const std::string& text : a.board_poses) poses.push_back(parseBoardPose(text));
  const DetectedSet set = detectSet(a.images, spec, toDetection(a.board), "board images");
  if (set.width != cam.camera.width || set.height != cam.camera.height)
    throw Error(fmt::format("the images are {}x{} but the camera in {} is {}x{}", set.width, set.height, a.camera,
                            cam.camera.width, cam.camera.height));
  if (a.board_poses.size() != 1 && a.board_poses.size() != set.files.size())
    throw CLI::ValidationError("--board-pose", fmt::format("give one pose for all images or one per image ({} images, "
                                                           "{} poses)",
                                                           set.files.size(), a.board_poses.size()));
  std::vector<GroundBoardView> views;
  for (std::size_t k = 0; k < set.files.size(); ++k) {
    const std::string name = set.files[k].filename().string();
    if (!set.detections[k].found) {
      fmt::print("  {:<24} no board: {}\n", name, set.detections[k].message);
      continue;
    }
    if (!set.detections[k].orientation_known)
      std::cerr << fmt::format("agrivo: warning: {}: the board's orientation could not be told from its colours "
                               "(use a board with an odd and an even number of corners, e.g. 9x6)\n",
                               name);
    views.push_back({makeView(name, set.detections[k]),
                     poses.size() == 1 ? poses[0] : poses[k]});
  }
  const GroundBoardResult r = calibrateGroundFromBoard(cam.camera, views);
  if (!r.ok) {
    std::cerr << "agrivo: error: " << (r.problems.empty() ? "no result" : r.problems.front()) << "\n";
    ctx.exit_code = 1;
    return;
  }
  for (std::size_t k = 0; k < views.size(); ++k) {
    const MountReport m = mountReport(r.view_T_BS[k]);
    fmt::print("  {:<24} RMS {:.3f} px; alone: height {:.2f} mm, pitch {:.3f} deg\n", views[k].view.label,
               r.view_rms_px[k], 1e3 * m.height_m, rad2deg(m.pitch_down_rad));
  }
  printMount(fmt::format("\ncamera over the ground ({} view(s), RMS {:.3f} px):", views.size(), r.rms_px), r.mount,
             &r.std_dev);
  printChange(cam, r.T_BS);
  fmt::print("\n");
  printVerdict(r.trustworthy, r.problems);
  if (!mayWrite(r.trustworthy, r.problems, a.force, ctx)) return;
  writeGround(a.out, cam, r.T_BS);
  ctx.exit_code = 0;
}

void runGroundStereo(const GroundArgs& a, const CameraCalibration& c0, Context& ctx) {
  if (a.camera1.empty()) throw CLI::RequiredError("--camera1 (cam1's sensor.yaml, with T_BS)");
  const CameraCalibration c1 = readCameraCalibration(a.camera1);
  if (!c0.has_T_BS || !c1.has_T_BS)
    throw Error("both camera files need a T_BS: the rig's relative pose and a nominal mounting");
  StereoRig rig;
  rig.cam0 = c0.camera;
  rig.cam1 = c1.camera;
  rig.T_B_S0 = c0.T_BS;
  rig.T_B_S1 = c1.T_BS;
  const cv::Mat l = readGrayImage(a.left), rr = readGrayImage(a.right);
  const StereoGroundResult r =
      groundFromStereo(rig, ImageViewU8(l.data, l.cols, l.rows, static_cast<std::ptrdiff_t>(l.step)),
                       ImageViewU8(rr.data, rr.cols, rr.rows, static_cast<std::ptrdiff_t>(rr.step)));
  if (!r.ok) {
    std::cerr << "agrivo: error: " << (r.problems.empty() ? "no result" : r.problems.front()) << "\n";
    ctx.exit_code = 1;
    return;
  }
  fmt::print("stereo over flat ground: {} points, {:.0f} % on the plane, plane RMS {:.2f} mm\n", r.points,
             100.0 * r.inlier_fraction, 1e3 * r.plane_rms_m);
  fmt::print("  cam0 height {:.2f} mm (std {:.2f} mm), optical axis {:.3f} deg from the ground normal\n",
             1e3 * r.height_m, 1e3 * r.height_std_m, rad2deg(r.tilt_from_down_rad));
  printMount("\ncam0 over the ground (x, y and heading kept from the input):", mountReport(r.T_B_S0), nullptr);
  printChange(c0, r.T_B_S0);
  fmt::print("\n");
  printVerdict(r.trustworthy, r.problems);
  if (!mayWrite(r.trustworthy, r.problems, a.force, ctx)) return;
  writeGround((fs::path(a.out) / "cam0" / "sensor.yaml").string(), c0, r.T_B_S0);
  writeGround((fs::path(a.out) / "cam1" / "sensor.yaml").string(), c1, r.T_B_S1);
  ctx.exit_code = 0;
}

void runGroundDrive(const GroundArgs& a, const CameraCalibration& cam, Context& ctx) {
  if (!cam.has_T_BS) throw Error(a.camera + ": the drive method refines a nominal T_BS; the file has none");
  if (!a.distance_given) throw CLI::RequiredError("--distance (the known distance driven, m)");
  if (!(a.distance > 0.0) || !std::isfinite(a.distance))
    throw CLI::ValidationError("--distance", fmt::format("the distance driven must be a positive number of metres, got {}",
                                                         a.distance));
  if (!(a.distance_std >= 0.0) || !std::isfinite(a.distance_std))
    throw CLI::ValidationError("--distance-std", fmt::format("the tolerance must be >= 0 m, got {}", a.distance_std));
  // Decode the drive once, keep the gray images in memory (a short drive: a few hundred frames).
  SequenceOptions so;
  so.calib = a.camera;
  std::unique_ptr<Sequence> seq = openSequence(a.drive, so);
  std::vector<cv::Mat> images;
  std::vector<TimeNs> stamps;
  while (std::optional<Frame> f = seq->next()) {
    images.push_back(f->left);
    stamps.push_back(f->t_ns);
  }
  if (images.size() < 5) throw Error(fmt::format("{}: only {} frame(s); a drive needs many", a.drive, images.size()));
  const FrameSource frames = [&](std::size_t k, ImageViewU8* img, TimeNs* t) {
    if (k >= images.size()) return false;
    const cv::Mat& m = images[k];
    *img = ImageViewU8(m.data, m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step));
    *t = stamps[k];
    return true;
  };
  DriveOptions o;
  o.distance_m = a.distance;
  o.distance_std_m = a.distance_std;
  o.refine_yaw = !a.no_yaw;
  o.odometer = a.preset == "seed" ? MonoGroundOptions::seedPreset() : MonoGroundOptions::defaultPreset();
  const DriveResult r = refineFromStraightDrive(cam.camera, cam.T_BS, frames, o);
  fmt::print("drive {}: {} frames, known distance {:.4f} m (std {:.4f} m), odometer preset {}\n", a.drive,
             images.size(), a.distance, a.distance_std, a.preset);
  for (const DriveRun& run : r.runs)
    fmt::print("  pitch {:.3f} deg height {:.2f} mm: measured {:.4f} m (lateral {:+.4f} m), residual {:.3f} px, {} "
               "tracked, {} lost\n",
               rad2deg(run.pitch_down_rad), 1e3 * run.height_m, run.displacement_m, run.lateral_m, run.mean_rms_px,
               run.frames_tracked, run.frames_lost);
  if (!r.ok) {
    printVerdict(false, r.problems);
    std::cerr << "agrivo: error: " << (r.problems.empty() ? "no result" : r.problems.front()) << "\n";
    ctx.exit_code = 1;
    return;
  }
  fmt::print("\nrefined: height {:.2f} mm (std {:.2f} mm), pitch {:.3f} deg ({}), yaw {:.3f} deg\n", 1e3 * r.height_m,
             1e3 * r.height_std_m, rad2deg(r.pitch_down_rad),
             r.pitch_observed ? fmt::format("std {:.3f} deg", rad2deg(r.pitch_std_rad)) : std::string("not observed, kept"),
             rad2deg(r.yaw_rad));
  fmt::print("  odometer distance: {:.4f} m before, {:.4f} m after ({:+.3f} % of the known distance)\n",
             r.measured_before_m, r.measured_after_m, 100.0 * (r.measured_after_m - a.distance) / a.distance);
  printChange(cam, r.T_BS);
  fmt::print("\n");
  printVerdict(r.trustworthy, r.problems);
  if (!mayWrite(r.trustworthy, r.problems, a.force, ctx)) return;
  writeGround(a.out, cam, r.T_BS);
  ctx.exit_code = 0;
}

void runGroundPair(const GroundArgs& a, const CameraCalibration& cam, Context& ctx) {
  if (a.pair.size() != 2) throw CLI::ValidationError("--pair", "give two images: IMG0 IMG1");
  if (a.poses.empty() == a.camera_motion.empty())
    throw CLI::ValidationError("--poses/--camera-motion", "the pair method needs the known motion: give --poses FILE "
                                                          "--pose-rows I,J or --camera-motion X,Y,Z,ROLL,PITCH,YAW");
  // The known motion: camera 1 in camera 0.
  SE3d T_c0_c1;
  std::string motion_from;
  if (!a.poses.empty()) {
    if (a.pose_rows.empty()) throw CLI::RequiredError("--pose-rows (the rows of IMG0 and IMG1 in --poses)");
    const std::vector<double> rows = parseNumbers(a.pose_rows, "--pose-rows", "I,J (two row numbers, from 0)", 2, 2);
    const LoadedTrajectory tr = readTrajectory(a.poses);
    for (double r : rows)
      if (r < 0.0 || r != std::floor(r) || r >= static_cast<double>(tr.trajectory.size()))
        throw CLI::ValidationError("--pose-rows", fmt::format("row {} is not in {} (rows 0 .. {})", r, a.poses,
                                                              tr.trajectory.size() - 1));
    const std::size_t i = static_cast<std::size_t>(rows[0]), j = static_cast<std::size_t>(rows[1]);
    T_c0_c1 = tr.trajectory[i].T_w_b.inverse() * tr.trajectory[j].T_w_b;
    motion_from = fmt::format("{} ({}), rows {} and {}", a.poses, toString(tr.format), i, j);
  } else {
    const std::vector<double> v =
        parseNumbers(a.camera_motion, "--camera-motion", "X,Y,Z,ROLL_DEG,PITCH_DEG,YAW_DEG (metres, degrees)", 6, 6);
    T_c0_c1 = SE3d::fromRollPitchYaw(deg2rad(v[3]), deg2rad(v[4]), deg2rad(v[5]), Eigen::Vector3d(v[0], v[1], v[2]));
    motion_from = "--camera-motion";
  }
  SE3d T_nominal;
  if (a.nominal_height > 0.0) {
    const MountReport m = cam.has_T_BS ? mountReport(cam.T_BS) : MountReport{};
    T_nominal = cameraMountPose(m.x_m, m.y_m, a.nominal_height, m.pitch_down_rad, m.yaw_rad, m.roll_rad);
  } else if (cam.has_T_BS) {
    T_nominal = cam.T_BS;
  } else {
    throw CLI::RequiredError("--height (the nominal camera height; " + a.camera + " has no T_BS)");
  }
  const cv::Mat i0 = readGrayImage(a.pair[0]), i1 = readGrayImage(a.pair[1]);
  for (const cv::Mat* m : {&i0, &i1})
    if (m->cols != cam.camera.width || m->rows != cam.camera.height)
      throw Error(fmt::format("the images are {}x{} but the camera in {} is {}x{}", m->cols, m->rows, a.camera,
                              cam.camera.width, cam.camera.height));
  GroundPairOptions o;
  o.max_range_m = a.max_range;
  o.half_width_m = a.half_width;
  const GroundPairFit r =
      fitGroundFromPair(cam.camera, T_nominal, ImageViewU8(i0.data, i0.cols, i0.rows, static_cast<std::ptrdiff_t>(i0.step)),
                        ImageViewU8(i1.data, i1.cols, i1.rows, static_cast<std::ptrdiff_t>(i1.step)), T_c0_c1, o);
  const Eigen::Vector3d t = T_c0_c1.translation();
  fmt::print("pair {} -> {}: known camera motion from {}: t = ({:.4f}, {:.4f}, {:.4f}) m, rotation {:.3f} deg\n",
             a.pair[0], a.pair[1], motion_from, t.x(), t.y(), t.z(), rad2deg(T_c0_c1.rotationAngle()));
  fmt::print("road window: {:.1f} to {:.1f} m ahead, {:.1f} m to either side (nominal height {:.3f} m)\n",
             o.min_range_m, o.max_range_m, o.half_width_m, mountReport(T_nominal).height_m);
  if (!r.ok) {
    printVerdict(false, r.problems);
    std::cerr << "agrivo: error: " << (r.problems.empty() ? "no result" : r.problems.front()) << "\n";
    ctx.exit_code = 1;
    return;
  }
  const double in = 100.0 * r.alignment.inliers / std::max(1, r.alignment.samples);
  fmt::print("photometric fit of the road plane: {} pixels, {:.0f} % following the plane, RMS {:.2f} grey "
             "(gain {:.3f}, bias {:+.2f}), {} iterations\n",
             r.alignment.samples, in, r.alignment.rms_grey, r.alignment.gain, r.alignment.bias, r.alignment.iterations);
  fmt::print("  height {:.2f} mm (std {:.2f} mm), pitch down {:.3f} deg (std {:.3f}), roll {:.3f} deg (std {:.3f})\n",
             1e3 * r.photometric_height_m, 1e3 * r.std_dev(0), rad2deg(r.pitch_down_rad), rad2deg(r.std_dev(1)),
             rad2deg(r.roll_rad), rad2deg(r.std_dev(2)));
  if (r.check.ok)
    fmt::print("  the pair measured with it (no known motion): {:.4f} m, known {:.4f} m ({:+.2f} %), heading {:+.4f} "
               "deg off\n",
               r.measured_translation_m, r.known_translation_m,
               100.0 * (r.measured_translation_m / r.known_translation_m - 1.0), rad2deg(r.check_heading_error_rad));
  printMount("\ncamera over the road (height scaled to the known translation; x, y, yaw kept):", mountReport(r.T_BS),
             nullptr);
  printChange(cam, r.T_BS);
  fmt::print("\n");
  printVerdict(r.trustworthy, r.problems);
  if (!mayWrite(r.trustworthy, r.problems, a.force, ctx)) return;
  writeGround(a.out, cam, r.T_BS);
  ctx.exit_code = 0;
}

void runGround(const GroundArgs& a, Context& ctx) {
  const int methods =
      !a.images.empty() + (!a.left.empty() || !a.right.empty()) + !a.drive.empty() + !a.pair.empty();
  if (methods != 1)
    throw CLI::ValidationError("method",
                               "give exactly one of --images (board on the ground), --left/--right (stereo over flat "
                               "ground), --drive (straight drive of known length) or --pair (two images with a known "
                               "motion)");
  const CameraCalibration cam = readCameraCalibration(a.camera);
  if (!a.images.empty()) {
    if (a.board_poses.empty()) throw CLI::RequiredError("--board-pose");
    runGroundBoard(a, cam, ctx);
  } else if (!a.drive.empty()) {
    runGroundDrive(a, cam, ctx);
  } else if (!a.pair.empty()) {
    runGroundPair(a, cam, ctx);
  } else {
    if (a.left.empty() || a.right.empty()) throw CLI::RequiredError("--left and --right");
    runGroundStereo(a, cam, ctx);
  }
}

void addIntrinsicOptions(CLI::App* cmd, std::string& model, bool& fix_aspect, bool& zero_tangent, bool& fix_k3,
                         double& max_view_error) {
  cmd->add_option("--model", model,
                  "lens model written: radtan (k1 k2 p1 p2 k3, OpenCV calibrateCamera) or fisheye (equidistant "
                  "k1..k4, cv::fisheye); the other is reported for comparison")
      ->check(CLI::IsMember({"radtan", "fisheye"}))
      ->capture_default_str();
  cmd->add_flag("--fix-aspect", fix_aspect, "fx = fy (CALIB_FIX_ASPECT_RATIO, as OpenCV's stored sample result)");
  cmd->add_flag("--zero-tangent", zero_tangent, "p1 = p2 = 0 (CALIB_ZERO_TANGENT_DIST)");
  cmd->add_flag("--fix-k3", fix_k3, "k3 = 0 (four radtan coefficients)");
  cmd->add_option("--max-view-error", max_view_error,
                  "reject a view whose RMS exceeds this (px) and 5x the median view RMS; 0: keep all")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

}  // namespace

void addCalibrateCommand(CLI::App& app, Context& ctx) {
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Camera calibration: intrinsics from board images, a stereo rig, and the camera's pose over the ground "
      "(docs/calibration.md).");
  cmd->require_subcommand(1);
  std::string boards = charucoAvailable() ? "chessboard, circle grids and ChArUco boards"
                                          : "chessboard and circle grids (ChArUco: OpenCV's aruco module is "
                                            "missing in this build)";

  auto ia = std::make_shared<IntrinsicsArgs>();
  CLI::App* intr = cmd->add_subcommand(
      "intrinsics",
      "Intrinsics from images of a board (" + boards +
          "): sub-pixel corners, radtan or fisheye model, per-image errors, rejection of bad views, coverage. "
          "Writes an ASL sensor.yaml and an OpenCV YAML; refuses (exit 1) when the result is not trustworthy "
          "(few views, poor coverage, high error) unless --force.");
  intr->add_option("--images", ia->images, "folder of images, or a pattern such as 'calib/left*.jpg'")->required();
  addBoardOptions(intr, ia->board, false);
  addIntrinsicOptions(intr, ia->model, ia->fix_aspect, ia->zero_tangent, ia->fix_k3, ia->max_view_error);
  intr->add_option("-o,--output", ia->out, "sensor.yaml to write")->required();
  intr->add_option("--opencv-yaml", ia->opencv_out, "OpenCV YAML to write (default: OUTPUT with .opencv.yml)");
  intr->add_option("--name", ia->name, "camera name written in the files")->capture_default_str();
  intr->add_option("--rate-hz", ia->rate_hz, "frame rate written in sensor.yaml (Hz)");
  intr->add_flag("--force", ia->force, "write even a calibration that is not trustworthy");
  intr->callback([ia, &ctx] { runIntrinsics(*ia, ctx); });

  auto sa = std::make_shared<StereoArgs>();
  CLI::App* st = cmd->add_subcommand(
      "stereo",
      "Both cameras' intrinsics and their relative pose from image pairs of a board (paired in name order); reports "
      "the baseline and its spread over subsets of the pairs, the epipolar error and the rectified row error. "
      "Writes OUTDIR/cam0/sensor.yaml and OUTDIR/cam1/sensor.yaml with T_BS.");
  st->add_option("--left", sa->left, "left images: folder or pattern")->required();
  st->add_option("--right", sa->right, "right images: folder or pattern")->required();
  addBoardOptions(st, sa->board, false);
  addIntrinsicOptions(st, sa->model, sa->fix_aspect, sa->zero_tangent, sa->fix_k3, sa->max_view_error);
  st->add_flag("--refine-intrinsics", sa->refine, "refine both cameras' intrinsics in the joint solve");
  st->add_option("-o,--output", sa->out_dir, "output folder (cam0/, cam1/)")->required();
  st->add_option("--cam0-pose", sa->cam0_pose,
                 "a sensor.yaml with cam0's T_BS on the vehicle (default: the body frame is cam0's frame)");
  st->add_option("--rate-hz", sa->rate_hz, "frame rate written in sensor.yaml (Hz)");
  st->add_flag("--force", sa->force, "write even a calibration that is not trustworthy");
  st->callback([sa, &ctx] { runStereo(*sa, ctx); });

  auto ga = std::make_shared<GroundArgs>();
  CLI::App* gr = cmd->add_subcommand(
      "ground",
      "The camera's pose over the ground (T_BS: height, pitch, roll, yaw) by one of four methods:\n"
      "  --images + --board-pose: a board lying flat on the ground at a known place in the vehicle frame;\n"
      "  --left/--right (+ --camera1): a downward stereo rig over flat ground (height and tilt from disparity);\n"
      "  --drive + --distance: a recorded straight drive over a known distance (mono; height and pitch so that\n"
      "    the mono odometer measures the distance, with its uncertainty);\n"
      "  --pair + --poses/--pose-rows or --camera-motion: two images of the road and the camera's known motion\n"
      "    between them, e.g. from a ground truth (height, pitch and roll from the road plane's image motion; a car's\n"
      "    forward camera, KITTI).\n"
      "Writes the input calibration with the new T_BS (ground-referenced body frame).");
  gr->add_option("--camera", ga->camera, "calibration of the camera (cam0): intrinsics and, for stereo and drive, "
                                         "the nominal T_BS")
      ->required();
  gr->add_option("--images", ga->images, "board method: images of the board on the ground (folder or pattern)");
  addBoardOptions(gr, ga->board, true);
  gr->add_option("--board-pose", ga->board_poses,
                 "board method: X,Y,YAW_DEG[,Z]: inner corner 0 of the board (the end corner whose outer diagonal "
                 "square is black; use a board with an odd and an even corner count, e.g. 9x6) at (X, Y) m in the "
                 "vehicle frame (x forward, y left), its row of COLS corners at YAW_DEG from x (towards y), its "
                 "face Z m above the ground; once for all images or once per image (name order)")
      ->take_all();
  gr->add_option("--camera1", ga->camera1, "stereo method: cam1's calibration with T_BS");
  gr->add_option("--left", ga->left, "stereo method: left image of flat ground");
  gr->add_option("--right", ga->right, "stereo method: right image of flat ground");
  gr->add_option("--drive", ga->drive, "drive method: the recorded sequence (ASL folder, image folder or video)");
  gr->add_option("--distance", ga->distance, "drive method: the known distance driven straight ahead (m)")
      ->each([ga](const std::string&) { ga->distance_given = true; });
  gr->add_option("--distance-std", ga->distance_std, "drive method: tolerance of that distance, 1 sigma (m)")
      ->capture_default_str();
  gr->add_option("--preset", ga->preset, "drive method: mono odometer preset")
      ->check(CLI::IsMember({"default", "seed"}))
      ->capture_default_str();
  gr->add_flag("--keep-yaw", ga->no_yaw, "drive method: do not set the yaw from the track's direction");
  gr->add_option("--pair", ga->pair, "pair method: IMG0 IMG1, two images of the road from the moving camera")
      ->expected(2);
  gr->add_option("--poses", ga->poses,
                 "pair method: trajectory of the CAMERA's poses (TUM, KITTI as its ground-truth poses/NN.txt, EuRoC "
                 "CSV; format detected), e.g. a ground truth");
  gr->add_option("--pose-rows", ga->pose_rows,
                 "pair method: I,J: the rows of IMG0 and IMG1 in --poses, counted from 0 (KITTI: the frame numbers)");
  gr->add_option("--camera-motion", ga->camera_motion,
                 "pair method, instead of --poses: X,Y,Z,ROLL_DEG,PITCH_DEG,YAW_DEG: pose of the camera at IMG1 in the "
                 "camera frame at IMG0 (OpenCV axes: x right, y down, z forward; R = Rz(yaw) Ry(pitch) Rx(roll))");
  gr->add_option("--height", ga->nominal_height,
                 "pair method: nominal camera height (m), the fit's start; needed when --camera has no T_BS (then "
                 "the camera is taken as level, looking along the vehicle's x axis)")
      ->check(CLI::PositiveNumber);
  gr->add_option("--max-range", ga->max_range, "pair method: road used up to this distance ahead (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  gr->add_option("--half-width", ga->half_width, "pair method: road used up to this far to either side (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  gr->add_option("-o,--output", ga->out, "sensor.yaml to write (stereo: output folder for cam0/, cam1/)")->required();
  gr->add_flag("--force", ga->force, "write even a result that is not trustworthy");
  gr->callback([ga, &ctx] { runGround(*ga, ctx); });
}

}  // namespace agrivo::cli
