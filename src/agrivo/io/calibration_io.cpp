#include "agrivo/io/calibration_io.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>

#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/files.h"

namespace agrivo {
namespace fs = std::filesystem;

std::string toString(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kSensorYaml:
      return "sensor.yaml";
    case CalibrationFormat::kOpenCvYaml:
      return "opencv-yaml";
    case CalibrationFormat::kOpenCvXml:
      return "opencv-xml";
    case CalibrationFormat::kRosCameraInfo:
      return "ros-camera-info";
    case CalibrationFormat::kKittiCalib:
      return "kitti-calib";
    case CalibrationFormat::kUnknown:
      break;
  }
  return "unknown";
}

namespace {

// ---------------------------------------------------------------------------------------------
// Reading YAML with file and line in every message.

std::string readWholeFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path.string(), 0, "file not found");
  if (fs::is_directory(path, ec)) throw IoError(path.string(), 0, "is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string(), 0, "cannot open file for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A loaded YAML document and the file it came from.
struct YamlDoc {
  fs::path path;
  YAML::Node root;

  std::string file() const { return path.string(); }
  static int lineOf(const YAML::Node& n) {
    const YAML::Mark m = n.Mark();
    return m.line >= 0 ? m.line + 1 : 0;
  }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& message) const {
    throw IoError(file(), lineOf(at), message);
  }
  [[noreturn]] void fail(int line, const std::string& message) const {
    throw IoError(file(), line, message);
  }
};

// OpenCV writes "%YAML:1.0", which is not a YAML 1.2 directive. Comment such directive lines
// out (keeping the line count, so that yaml-cpp's line numbers still match the file).
std::string stripOpenCvDirectives(std::string text) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t eol = text.find('\n', pos);
    const std::size_t len = (eol == std::string::npos ? text.size() : eol) - pos;
    const std::string_view line(text.data() + pos, len);
    if (line.starts_with("%YAML")) {
      text[pos] = '#';
    } else if (!line.empty() && line.find_first_not_of(" \t\r") != std::string_view::npos &&
               !line.starts_with("#") && !line.starts_with("%")) {
      break;  // directives come only before the first content line
    }
    if (eol == std::string::npos) break;
    pos = eol + 1;
  }
  return text;
}

YamlDoc loadYaml(const fs::path& path) {
  const std::string text = stripOpenCvDirectives(readWholeFile(path));
  YamlDoc doc{path, {}};
  try {
    doc.root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw IoError(path.string(), e.mark.line >= 0 ? e.mark.line + 1 : 0,
                  "malformed YAML: " + e.msg);
  }
  if (!doc.root.IsMap()) throw IoError(path.string(), 0, "expected a YAML map of keys at the top");
  return doc;
}

YAML::Node optionalKey(const YAML::Node& parent, const std::string& key) {
  const YAML::Node& p = parent;  // const access: never inserts
  return p[key];
}

YAML::Node requireKey(const YamlDoc& doc, const YAML::Node& parent, const std::string& key,
                      const std::string& where = "") {
  YAML::Node n = optionalKey(parent, key);
  if (!n || n.IsNull())
    doc.fail(parent, "missing key '" + key + "'" + (where.empty() ? "" : " in " + where));
  return n;
}

std::string scalarText(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "nothing";
}

double asDouble(const YamlDoc& doc, const YAML::Node& n, const std::string& key) {
  double v = 0.0;
  bool ok = n.IsScalar();
  if (ok) {
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok) doc.fail(n, "key '" + key + "': expected a number, got " + scalarText(n));
  if (!std::isfinite(v)) doc.fail(n, "key '" + key + "': value is not a finite number");
  return v;
}

int asInt(const YamlDoc& doc, const YAML::Node& n, const std::string& key) {
  const double v = asDouble(doc, n, key);
  if (v != std::floor(v) || std::abs(v) > 1e9)
    doc.fail(n, "key '" + key + "': expected an integer, got " + scalarText(n));
  return static_cast<int>(v);
}

std::string asString(const YamlDoc& doc, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) doc.fail(n, "key '" + key + "': expected a text value, got " + scalarText(n));
  return n.Scalar();
}

std::vector<double> asDoubles(const YamlDoc& doc, const YAML::Node& n, const std::string& key) {
  if (!n.IsSequence()) doc.fail(n, "key '" + key + "': expected a list of numbers");
  std::vector<double> out;
  out.reserve(n.size());
  for (std::size_t i = 0; i < n.size(); ++i)
    out.push_back(asDouble(doc, n[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

// A {rows, cols, data} matrix (sensor.yaml T_BS, ROS matrices, OpenCV !!opencv-matrix).
std::vector<double> asMatrix(const YamlDoc& doc, const YAML::Node& n, const std::string& key,
                             int expect_rows, int expect_cols) {
  if (!n.IsMap()) doc.fail(n, "key '" + key + "': expected a matrix {rows, cols, data}");
  const std::vector<double> data =
      asDoubles(doc, requireKey(doc, n, "data", "'" + key + "'"), key + ".data");
  int rows = expect_rows, cols = expect_cols;
  if (optionalKey(n, "rows")) rows = asInt(doc, optionalKey(n, "rows"), key + ".rows");
  if (optionalKey(n, "cols")) cols = asInt(doc, optionalKey(n, "cols"), key + ".cols");
  if (expect_rows > 0 && expect_cols > 0 && (rows != expect_rows || cols != expect_cols))
    doc.fail(n, "key '" + key + "': expected a " + std::to_string(expect_rows) + "x" +
                    std::to_string(expect_cols) + " matrix, got " + std::to_string(rows) + "x" +
                    std::to_string(cols));
  if (rows >= 0 && cols >= 0 && static_cast<std::size_t>(rows) * cols != data.size())
    doc.fail(n, "key '" + key + "': " + std::to_string(rows) + "x" + std::to_string(cols) +
                    " matrix needs " + std::to_string(rows * cols) + " values, data has " +
                    std::to_string(data.size()));
  return data;
}

// ---------------------------------------------------------------------------------------------
// Shared validation.

// T_BS from 16 row-major values; checks it is a proper rigid transform.
SE3d rigidFromRowMajor(const std::string& file, int line, const std::string& key,
                       const std::vector<double>& v) {
  if (v.size() != 16)
    throw IoError(file, line,
                  "key '" + key + "': expected 16 values (4x4), got " + std::to_string(v.size()));
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
  if (!T.allFinite()) throw IoError(file, line, "key '" + key + "': non-finite value");
  const Eigen::RowVector4d last = T.row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6)
    throw IoError(file, line, "key '" + key + "': last row must be [0, 0, 0, 1]");
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double ortho_err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho_err > 1e-4 || R.determinant() <= 0.0) {
    std::ostringstream os;
    os << "key '" << key << "': rotation part is not a proper rotation (|R^T R - I| = " << ortho_err
       << ", det = " << R.determinant() << ")";
    throw IoError(file, line, os.str());
  }
  return SE3d::fromMatrix(T);
}

void checkIntrinsics(const std::string& file, int line, const std::string& key, double fx,
                     double fy, double cx, double cy) {
  if (!(fx > 0.0) || !(fy > 0.0))
    throw IoError(file, line,
                  "key '" + key + "': focal lengths must be positive, got fx = " +
                      std::to_string(fx) + ", fy = " + std::to_string(fy));
  if (!std::isfinite(cx) || !std::isfinite(cy))
    throw IoError(file, line, "key '" + key + "': principal point is not finite");
}

void checkResolution(const std::string& file, int line, const std::string& key, int w, int h) {
  if (w <= 0 || h <= 0)
    throw IoError(file, line,
                  "key '" + key + "': image size must be positive, got " + std::to_string(w) + "x" +
                      std::to_string(h));
}

// Sets the distortion from a model and coefficient list, checking the count per model.
// OpenCV's longer radtan vectors (8, 12, 14: rational / thin prism / tilted) keep the first
// five coefficients; non-zero extra terms are reported as a warning.
void setDistortion(CameraCalibration& c, const std::string& file, int line, const std::string& key,
                   DistortionModel model, std::vector<double> coeffs) {
  const std::size_t n = coeffs.size();
  auto bad = [&](const std::string& need) {
    throw IoError(file, line,
                  "key '" + key + "': " + toString(model) + " distortion needs " + need +
                      " coefficients, got " + std::to_string(n));
  };
  switch (model) {
    case DistortionModel::kNone:
      for (double k : coeffs)
        if (k != 0.0)
          throw IoError(file, line, "key '" + key + "': model none with non-zero coefficients");
      coeffs.clear();
      break;
    case DistortionModel::kEquidistant:
      if (n != 4) bad("4");
      break;
    case DistortionModel::kRadTan:
      if (n == 8 || n == 12 || n == 14) {
        const bool extra =
            std::any_of(coeffs.begin() + 5, coeffs.end(), [](double k) { return k != 0.0; });
        if (extra)
          c.warnings.push_back("key '" + key + "': " + std::to_string(n) +
                               " coefficients; agrivo's radtan model keeps k1, k2, p1, p2, k3 and "
                               "drops the non-zero higher terms");
        coeffs.resize(5);
      } else if (n != 4 && n != 5) {
        bad("4 or 5 (or OpenCV's 8, 12, 14)");
      }
      break;
  }
  c.camera.model = model;
  c.camera.distortion = std::move(coeffs);
}

DistortionModel parseModel(const std::string& file, int line, const std::string& key,
                           const std::string& name) {
  const std::optional<DistortionModel> m = distortionModelFromString(name);
  if (!m)
    throw IoError(file, line,
                  "key '" + key + "': unknown distortion model '" + name +
                      "' (expected radtan, plumb_bob, rational_polynomial, "
                      "equidistant or none)");
  return *m;
}

void finalCheck(const CameraCalibration& c) {
  std::string why;
  if (!c.camera.isValid(&why)) throw IoError(c.source.string(), 0, "invalid camera: " + why);
}

// ---------------------------------------------------------------------------------------------
// Writing.

std::string num(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, res.ptr);
  // Keep floats recognisable as such for readers that type by text (OpenCV, PyYAML).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string numList(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (ch == '\n' || ch == '\r') {
      out += ' ';
      continue;
    }
    out += ch;
  }
  return out + "\"";
}

std::vector<double> rowMajor4x4(const SE3d& T) {
  const Eigen::Matrix4d M = T.matrix();
  std::vector<double> v;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v.push_back(M(r, c));
  return v;
}

void checkWritable(const CameraCalibration& calib) {
  std::string why;
  if (!calib.camera.isValid(&why)) throw InvalidArgument("cannot write calibration: " + why);
}

void writeText(const fs::path& path, const std::string& text) {
  std::ofstream out = openForWriting(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw IoError(path.string(), 0, "write failed");
}

std::string openCvMatrix(int rows, int cols, const std::vector<double>& data) {
  std::ostringstream os;
  os << "!!opencv-matrix\n   rows: " << rows << "\n   cols: " << cols << "\n   dt: d\n   data: [ ";
  for (std::size_t i = 0; i < data.size(); ++i) os << (i ? ", " : "") << num(data[i]);
  os << " ]\n";
  return os.str();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// sensor.yaml

CameraCalibration readSensorYaml(const fs::path& path) {
  const YamlDoc doc = loadYaml(path);
  const std::string file = doc.file();
  CameraCalibration c;
  c.source = path;
  c.format = CalibrationFormat::kSensorYaml;

  if (YAML::Node t = optionalKey(doc.root, "sensor_type");
      t && t.IsScalar() && t.Scalar() != "camera")
    doc.fail(t, "key 'sensor_type': expected 'camera', got '" + t.Scalar() + "'");
  if (YAML::Node n = optionalKey(doc.root, "comment"); n && n.IsScalar()) c.name = n.Scalar();

  if (YAML::Node n = optionalKey(doc.root, "camera_model")) {
    const std::string model = asString(doc, n, "camera_model");
    if (model != "pinhole")
      doc.fail(n, "key 'camera_model': only 'pinhole' is supported, got '" + model + "'");
  }

  const YAML::Node res = requireKey(doc, doc.root, "resolution");
  const std::vector<double> wh = asDoubles(doc, res, "resolution");
  if (wh.size() != 2) doc.fail(res, "key 'resolution': expected [width, height]");
  c.camera.width = static_cast<int>(wh[0]);
  c.camera.height = static_cast<int>(wh[1]);
  checkResolution(file, YamlDoc::lineOf(res), "resolution", c.camera.width, c.camera.height);

  const YAML::Node intr = requireKey(doc, doc.root, "intrinsics");
  const std::vector<double> k = asDoubles(doc, intr, "intrinsics");
  if (k.size() != 4)
    doc.fail(intr, "key 'intrinsics': expected [fu, fv, cu, cv] (4 values), got " +
                       std::to_string(k.size()));
  checkIntrinsics(file, YamlDoc::lineOf(intr), "intrinsics", k[0], k[1], k[2], k[3]);
  c.camera.fx = k[0];
  c.camera.fy = k[1];
  c.camera.cx = k[2];
  c.camera.cy = k[3];

  const YAML::Node dm = optionalKey(doc.root, "distortion_model");
  const YAML::Node dc = optionalKey(doc.root, "distortion_coefficients");
  if (dm && !dm.IsNull()) {
    const DistortionModel model = parseModel(file, YamlDoc::lineOf(dm), "distortion_model",
                                             asString(doc, dm, "distortion_model"));
    std::vector<double> coeffs;
    if (model != DistortionModel::kNone)
      coeffs = asDoubles(doc, requireKey(doc, doc.root, "distortion_coefficients"),
                         "distortion_coefficients");
    else if (dc && !dc.IsNull())
      coeffs = asDoubles(doc, dc, "distortion_coefficients");
    setDistortion(c, file, YamlDoc::lineOf(dc ? dc : dm), "distortion_coefficients", model,
                  std::move(coeffs));
  } else if (dc && !dc.IsNull()) {
    doc.fail(dc, "key 'distortion_coefficients' given without 'distortion_model'");
  }

  if (YAML::Node t = optionalKey(doc.root, "T_BS"); t && !t.IsNull()) {
    const std::vector<double> v = asMatrix(doc, t, "T_BS", 4, 4);
    c.T_BS = rigidFromRowMajor(file, YamlDoc::lineOf(t), "T_BS", v);
    c.has_T_BS = true;
  }
  if (YAML::Node r = optionalKey(doc.root, "rate_hz"); r && !r.IsNull()) {
    c.rate_hz = asDouble(doc, r, "rate_hz");
    if (c.rate_hz < 0.0) doc.fail(r, "key 'rate_hz': must not be negative");
  }
  if (YAML::Node b = optionalKey(doc.root, "body_frame"); b && b.IsScalar())
    c.ground_referenced = b.Scalar() == "ground";
  finalCheck(c);
  return c;
}

void writeSensorYaml(const fs::path& path, const CameraCalibration& calib, bool opencv_directive) {
  checkWritable(calib);
  const Camera& cam = calib.camera;
  std::vector<double> coeffs = cam.distortion;
  std::string model = toString(cam.model);
  if (cam.model == DistortionModel::kNone) {
    // Kalibr-style tools know no "none": an undistorted pinhole is radtan with zeros.
    model = "radtan";
    coeffs.assign(4, 0.0);
  }
  std::ostringstream os;
  if (opencv_directive) os << "%YAML:1.0\n";
  os << "# EuRoC / ASL sensor.yaml (written by agrivo)\n"
     << "sensor_type: camera\n"
     << "comment: " << quoted(calib.name) << "\n\n"
     << "# Sensor extrinsics wrt. the body-frame (camera pose in the body frame, row-major).\n"
     << "T_BS:\n  cols: 4\n  rows: 4\n  data: " << numList(rowMajor4x4(calib.T_BS)) << "\n";
  if (calib.ground_referenced)
    os << "# The body frame is on the ground under the turning centre (REP-103).\n"
       << "body_frame: ground\n";
  os << "\n# Camera specific definitions.\n"
     << "rate_hz: " << num(calib.rate_hz) << "\n"
     << "resolution: [" << cam.width << ", " << cam.height << "]\n"
     << "camera_model: pinhole\n"
     << "intrinsics: " << numList({cam.fx, cam.fy, cam.cx, cam.cy}) << " # fu, fv, cu, cv\n"
     << "distortion_model: " << model << "\n"
     << "distortion_coefficients: " << numList(coeffs) << "\n";
  writeText(path, os.str());
}

// ---------------------------------------------------------------------------------------------
// OpenCV FileStorage (YAML through yaml-cpp, XML through cv::FileStorage).

namespace {

// The keys of an OpenCV calibration file, as read by either back end.
struct OpenCvFields {
  std::string name;
  std::optional<int> width, height;
  int size_line = 0;
  std::vector<double> K;
  int K_line = 0;
  std::vector<double> D;
  bool has_D = false;
  int D_line = 0;
  std::string model_name;  // our "distortion_model" key, or "" (then decided by fisheye_model)
  bool fisheye = false;
  double rate_hz = 0.0;
  std::vector<double> T_BS;
  int T_line = 0;
  bool ground_referenced = false;
};

CameraCalibration buildOpenCv(const fs::path& path, CalibrationFormat format, OpenCvFields f) {
  const std::string file = path.string();
  CameraCalibration c;
  c.source = path;
  c.format = format;
  c.name = f.name;
  if (!f.width || !f.height)
    throw IoError(file, f.size_line,
                  std::string("missing key '") + (f.width ? "image_height" : "image_width") + "'");
  c.camera.width = *f.width;
  c.camera.height = *f.height;
  checkResolution(file, f.size_line, "image_width/image_height", c.camera.width, c.camera.height);
  if (f.K.size() != 9)
    throw IoError(file, f.K_line,
                  "key 'camera_matrix': expected a 3x3 matrix, got " + std::to_string(f.K.size()) +
                      " values");
  checkIntrinsics(file, f.K_line, "camera_matrix", f.K[0], f.K[4], f.K[2], f.K[5]);
  if (std::abs(f.K[1]) > 1e-9 || f.K[3] != 0.0 || f.K[6] != 0.0 || f.K[7] != 0.0 ||
      std::abs(f.K[8] - 1.0) > 1e-9)
    throw IoError(
        file, f.K_line,
        "key 'camera_matrix': expected [fx 0 cx; 0 fy cy; 0 0 1] (skew is not supported)");
  c.camera.fx = f.K[0];
  c.camera.fy = f.K[4];
  c.camera.cx = f.K[2];
  c.camera.cy = f.K[5];
  DistortionModel model = DistortionModel::kRadTan;
  if (!f.model_name.empty())
    model = parseModel(file, f.D_line, "distortion_model", f.model_name);
  else if (f.fisheye)
    model = DistortionModel::kEquidistant;
  else if (!f.has_D)
    model = DistortionModel::kNone;
  setDistortion(c, file, f.D_line, "distortion_coefficients", model, f.D);
  c.rate_hz = f.rate_hz;
  if (!f.T_BS.empty()) {
    c.T_BS = rigidFromRowMajor(file, f.T_line, "T_BS", f.T_BS);
    c.has_T_BS = true;
  }
  c.ground_referenced = f.ground_referenced;
  finalCheck(c);
  return c;
}

std::vector<double> openCvYamlMatrix(const YamlDoc& doc, const YAML::Node& n,
                                     const std::string& key) {
  if (n.IsMap()) return asMatrix(doc, n, key, -1, -1);
  return asDoubles(doc, n, key);  // a plain list is accepted too
}

}  // namespace

CameraCalibration readOpenCvYaml(const fs::path& path) {
  const YamlDoc doc = loadYaml(path);
  OpenCvFields f;
  const YAML::Node& r = doc.root;
  if (YAML::Node n = optionalKey(r, "camera_name"); n && n.IsScalar()) f.name = n.Scalar();
  if (YAML::Node n = optionalKey(r, "image_width")) {
    f.width = asInt(doc, n, "image_width");
    f.size_line = YamlDoc::lineOf(n);
  }
  if (YAML::Node n = optionalKey(r, "image_height")) f.height = asInt(doc, n, "image_height");
  const YAML::Node K = requireKey(doc, r, "camera_matrix");
  f.K = openCvYamlMatrix(doc, K, "camera_matrix");
  f.K_line = YamlDoc::lineOf(K);
  if (YAML::Node D = optionalKey(r, "distortion_coefficients"); D && !D.IsNull()) {
    f.D = openCvYamlMatrix(doc, D, "distortion_coefficients");
    f.has_D = true;
    f.D_line = YamlDoc::lineOf(D);
  }
  if (YAML::Node n = optionalKey(r, "distortion_model"); n && !n.IsNull())
    f.model_name = asString(doc, n, "distortion_model");
  if (YAML::Node n = optionalKey(r, "fisheye_model"); n && !n.IsNull())
    f.fisheye = asDouble(doc, n, "fisheye_model") != 0.0;
  if (YAML::Node n = optionalKey(r, "rate_hz"); n && !n.IsNull())
    f.rate_hz = asDouble(doc, n, "rate_hz");
  if (YAML::Node n = optionalKey(r, "T_BS"); n && !n.IsNull()) {
    f.T_BS = openCvYamlMatrix(doc, n, "T_BS");
    f.T_line = YamlDoc::lineOf(n);
  }
  if (YAML::Node n = optionalKey(r, "ground_referenced"); n && !n.IsNull())
    f.ground_referenced = asDouble(doc, n, "ground_referenced") != 0.0;
  return buildOpenCv(path, CalibrationFormat::kOpenCvYaml, std::move(f));
}

CameraCalibration readOpenCvXml(const fs::path& path) {
  const std::string file = path.string();
  readWholeFile(path);  // existence and readability, with our messages
  cv::FileStorage fsr;
  try {
    if (!fsr.open(file, cv::FileStorage::READ | cv::FileStorage::FORMAT_XML))
      throw IoError(file, 0, "cannot open as OpenCV XML");
  } catch (const cv::Exception& e) {
    throw IoError(file, 0, "malformed OpenCV XML: " + e.msg);
  }
  OpenCvFields f;
  auto readMat = [&](const char* key, std::vector<double>* out) {
    const cv::FileNode n = fsr[key];
    if (n.empty() || n.isNone()) return false;
    cv::Mat m;
    try {
      n >> m;
    } catch (const cv::Exception& e) {
      throw IoError(file, 0, std::string("key '") + key + "': " + e.msg);
    }
    if (m.empty())
      throw IoError(file, 0, std::string("key '") + key + "': expected an opencv-matrix");
    cv::Mat md;
    m.convertTo(md, CV_64F);
    md = md.reshape(1, 1).clone();
    out->assign(md.ptr<double>(), md.ptr<double>() + md.total());
    for (double v : *out)
      if (!std::isfinite(v))
        throw IoError(file, 0, std::string("key '") + key + "': non-finite value");
    return true;
  };
  auto readNum = [&](const char* key, double* out) {
    const cv::FileNode n = fsr[key];
    if (n.empty() || n.isNone()) return false;
    if (!n.isReal() && !n.isInt())
      throw IoError(file, 0, std::string("key '") + key + "': expected a number");
    *out = static_cast<double>(n);
    if (!std::isfinite(*out))
      throw IoError(file, 0, std::string("key '") + key + "': not a finite number");
    return true;
  };
  try {
    double v = 0.0;
    if (readNum("image_width", &v)) f.width = static_cast<int>(v);
    if (readNum("image_height", &v)) f.height = static_cast<int>(v);
    if (!readMat("camera_matrix", &f.K)) throw IoError(file, 0, "missing key 'camera_matrix'");
    f.has_D = readMat("distortion_coefficients", &f.D);
    if (const cv::FileNode n = fsr["distortion_model"]; n.isString()) f.model_name = n.string();
    if (const cv::FileNode n = fsr["camera_name"]; n.isString()) f.name = n.string();
    if (readNum("fisheye_model", &v)) f.fisheye = v != 0.0;
    readNum("rate_hz", &f.rate_hz);
    readMat("T_BS", &f.T_BS);
    if (readNum("ground_referenced", &v)) f.ground_referenced = v != 0.0;
  } catch (const cv::Exception& e) {
    throw IoError(file, 0, "malformed OpenCV XML: " + e.msg);
  }
  return buildOpenCv(path, CalibrationFormat::kOpenCvXml, std::move(f));
}

void writeOpenCvYaml(const fs::path& path, const CameraCalibration& calib) {
  checkWritable(calib);
  const Camera& cam = calib.camera;
  std::vector<double> coeffs = cam.distortion;
  if (cam.model == DistortionModel::kNone) coeffs.assign(5, 0.0);
  std::ostringstream os;
  os << "%YAML:1.0\n---\n";
  if (!calib.name.empty()) os << "camera_name: " << quoted(calib.name) << "\n";
  os << "image_width: " << cam.width << "\n"
     << "image_height: " << cam.height << "\n"
     << "camera_matrix: "
     << openCvMatrix(3, 3, {cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0})
     << "distortion_model: " << toString(cam.model) << "\n"
     << "fisheye_model: " << (cam.model == DistortionModel::kEquidistant ? 1 : 0) << "\n"
     << "distortion_coefficients: " << openCvMatrix(static_cast<int>(coeffs.size()), 1, coeffs);
  if (calib.rate_hz > 0.0) os << "rate_hz: " << num(calib.rate_hz) << "\n";
  if (calib.has_T_BS) {
    os << "T_BS: " << openCvMatrix(4, 4, rowMajor4x4(calib.T_BS));
    os << "ground_referenced: " << (calib.ground_referenced ? 1 : 0) << "\n";
  }
  writeText(path, os.str());
}

// ---------------------------------------------------------------------------------------------
// ROS camera_info

CameraCalibration readRosCameraInfo(const fs::path& path) {
  const YamlDoc doc = loadYaml(path);
  const std::string file = doc.file();
  const YAML::Node& r = doc.root;
  CameraCalibration c;
  c.source = path;
  c.format = CalibrationFormat::kRosCameraInfo;
  if (YAML::Node n = optionalKey(r, "camera_name"); n && n.IsScalar()) c.name = n.Scalar();
  const YAML::Node w = requireKey(doc, r, "image_width");
  c.camera.width = asInt(doc, w, "image_width");
  c.camera.height = asInt(doc, requireKey(doc, r, "image_height"), "image_height");
  checkResolution(file, YamlDoc::lineOf(w), "image_width/image_height", c.camera.width,
                  c.camera.height);
  const YAML::Node Kn = requireKey(doc, r, "camera_matrix");
  const std::vector<double> K = asMatrix(doc, Kn, "camera_matrix", 3, 3);
  checkIntrinsics(file, YamlDoc::lineOf(Kn), "camera_matrix", K[0], K[4], K[2], K[5]);
  c.camera.fx = K[0];
  c.camera.fy = K[4];
  c.camera.cx = K[2];
  c.camera.cy = K[5];
  const YAML::Node dm = requireKey(doc, r, "distortion_model");
  const DistortionModel model = parseModel(file, YamlDoc::lineOf(dm), "distortion_model",
                                           asString(doc, dm, "distortion_model"));
  std::vector<double> D;
  const YAML::Node Dn = optionalKey(r, "distortion_coefficients");
  if (Dn && !Dn.IsNull())
    D = asMatrix(doc, Dn, "distortion_coefficients", -1, -1);
  else if (model != DistortionModel::kNone)
    doc.fail(r, "missing key 'distortion_coefficients'");
  const std::string dname = dm.Scalar();
  if (dname == "rational_polynomial" && D.size() != 8)
    doc.fail(Dn, "key 'distortion_coefficients': rational_polynomial needs 8 coefficients, got " +
                     std::to_string(D.size()));
  if (dname == "plumb_bob" && D.size() != 5)
    doc.fail(Dn, "key 'distortion_coefficients': plumb_bob needs 5 coefficients, got " +
                     std::to_string(D.size()));
  setDistortion(c, file, YamlDoc::lineOf(Dn ? Dn : dm), "distortion_coefficients", model, D);
  if (YAML::Node P = optionalKey(r, "projection_matrix"); P && !P.IsNull()) {
    const std::vector<double> p = asMatrix(doc, P, "projection_matrix", 3, 4);
    Eigen::Matrix<double, 3, 4> Pm;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) Pm(i, j) = p[static_cast<std::size_t>(i * 4 + j)];
    c.projection = Pm;
  }
  if (YAML::Node R = optionalKey(r, "rectification_matrix"); R && !R.IsNull())
    asMatrix(doc, R, "rectification_matrix", 3, 3);  // validated; agrivo does not use it
  finalCheck(c);
  return c;
}

// ---------------------------------------------------------------------------------------------
// Any format

CameraCalibration readCameraCalibration(const fs::path& path) {
  const std::string text = readWholeFile(path);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return std::tolower(ch); });
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (ext == ".xml" || (first != std::string::npos && text.compare(first, 5, "<?xml") == 0))
    return readOpenCvXml(path);
  const YamlDoc doc = loadYaml(path);
  const YAML::Node& r = doc.root;
  if (optionalKey(r, "intrinsics") || optionalKey(r, "camera_model") ||
      optionalKey(r, "sensor_type"))
    return readSensorYaml(path);
  if (const YAML::Node K = optionalKey(r, "camera_matrix")) {
    const bool opencv_tagged =
        K.Tag().find("opencv-matrix") != std::string::npos || (K.IsMap() && optionalKey(K, "dt"));
    const bool ros_keys = optionalKey(r, "camera_name") || optionalKey(r, "projection_matrix") ||
                          optionalKey(r, "rectification_matrix");
    return (opencv_tagged || !ros_keys) ? readOpenCvYaml(path) : readRosCameraInfo(path);
  }
  if (optionalKey(r, "P0"))
    doc.fail(r, "this looks like a KITTI calib.txt; open the sequence folder instead");
  if (optionalKey(r, "cam0"))
    doc.fail(r,
             "this looks like a Kalibr camchain (cam0: ...), which is not supported; "
             "use one sensor.yaml per camera");
  doc.fail(r,
           "unrecognised calibration format: expected the keys 'intrinsics' (sensor.yaml) or "
           "'camera_matrix' (OpenCV, ROS camera_info)");
}

// ---------------------------------------------------------------------------------------------
// Mounting

SE3d cameraPoseFromMounting(const CameraMounting& m) {
  return cameraMountPose(m.x_m, m.y_m, m.height_m, deg2rad(m.pitch_deg), deg2rad(m.yaw_deg),
                         deg2rad(m.roll_deg));
}

CameraMounting readCameraMounting(const fs::path& path) {
  const YamlDoc doc = loadYaml(path);
  CameraMounting m;
  const YAML::Node h = requireKey(doc, doc.root, "height_m");
  m.height_m = asDouble(doc, h, "height_m");
  if (!(m.height_m > 0.0)) doc.fail(h, "key 'height_m': camera height must be positive");
  auto opt = [&](const char* key, double* out) {
    if (YAML::Node n = optionalKey(doc.root, key); n && !n.IsNull()) *out = asDouble(doc, n, key);
  };
  opt("pitch_deg", &m.pitch_deg);
  opt("roll_deg", &m.roll_deg);
  opt("yaw_deg", &m.yaw_deg);
  opt("x_m", &m.x_m);
  opt("y_m", &m.y_m);
  return m;
}

}  // namespace agrivo
