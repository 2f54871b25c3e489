#include "agrivo/io/trajectory_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "agrivo/core/error.h"
#include "agrivo/io/files.h"

namespace agrivo {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool isCommentOrBlank(std::string_view line) {
  line = trim(line);
  return line.empty() || line.front() == '#';
}

/// Splits on commas (EuRoC) or on white space (the others).
std::vector<std::string_view> splitFields(std::string_view line, bool commas) {
  std::vector<std::string_view> fields;
  if (commas) {
    std::size_t start = 0;
    while (true) {
      const std::size_t end = line.find(',', start);
      fields.push_back(trim(line.substr(start, end - start)));
      if (end == std::string_view::npos) break;
      start = end + 1;
    }
    if (!fields.empty() && fields.back().empty()) fields.pop_back();  // trailing comma
    return fields;
  }
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

struct LineReader {
  const std::filesystem::path& file;
  std::ifstream in;
  std::string line;
  int number = 0;

  explicit LineReader(const std::filesystem::path& f) : file(f), in(f) {
    if (!in) throw IoError(file.string(), 0, "cannot open file");
  }
  /// Next line that is neither blank nor a comment; false at the end.
  bool nextData() {
    while (std::getline(in, line)) {
      ++number;
      if (!isCommentOrBlank(line)) return true;
    }
    return false;
  }
  [[noreturn]] void fail(const std::string& message) const {
    throw IoError(file.string(), number, message);
  }
};

double parseNumber(const LineReader& r, std::string_view text, std::size_t column) {
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (!text.empty() && *begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || text.empty())
    r.fail(fmt::format("column {}: '{}' is not a number", column + 1, text));
  if (!std::isfinite(value)) r.fail(fmt::format("column {}: '{}' is not finite", column + 1, text));
  return value;
}

Eigen::Quaterniond checkedQuaternion(const LineReader& r, double w, double x, double y, double z,
                                     double tolerance) {
  const Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (norm < 1e-12) r.fail("zero quaternion");
  if (std::fabs(norm - 1.0) > tolerance)
    r.fail(fmt::format("quaternion is not a unit quaternion (norm {})", norm));
  return q.normalized();
}

Eigen::Matrix<double, 3, 4> checkedMatrix(const LineReader& r,
                                          const std::vector<std::string_view>& fields,
                                          std::size_t first, double tolerance) {
  Eigen::Matrix<double, 3, 4> M;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 4; ++col) {
      const std::size_t k = first + static_cast<std::size_t>(row * 4 + col);
      M(row, col) = parseNumber(r, fields[k], k);
    }
  const Eigen::Matrix3d R = M.leftCols<3>();
  const double deviation = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (deviation > tolerance || R.determinant() <= 0.0)
    r.fail(fmt::format("the 3x3 part is not a rotation matrix (|R^T R - I| = {})", deviation));
  return M;
}

TrajectoryFormat formatFromFields(std::string_view line) {
  if (line.find(',') != std::string_view::npos) return TrajectoryFormat::kEuroc;
  switch (splitFields(line, false).size()) {
    case 8:
      return TrajectoryFormat::kTum;
    case 12:
      return TrajectoryFormat::kKitti;
    case 13:
      return TrajectoryFormat::kKittiIndexed;
    default:
      return TrajectoryFormat::kAuto;
  }
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::size_t expectedColumns(TrajectoryFormat f) {
  switch (f) {
    case TrajectoryFormat::kTum:
      return 8;
    case TrajectoryFormat::kKitti:
      return 12;
    case TrajectoryFormat::kKittiIndexed:
      return 13;
    case TrajectoryFormat::kEuroc:
      return 8;  // at least
    case TrajectoryFormat::kAuto:
      break;
  }
  return 0;
}

}  // namespace

std::string toString(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kAuto:
      return "auto";
    case TrajectoryFormat::kTum:
      return "tum";
    case TrajectoryFormat::kKitti:
      return "kitti";
    case TrajectoryFormat::kKittiIndexed:
      return "kitti-indexed";
    case TrajectoryFormat::kEuroc:
      return "euroc";
  }
  return "unknown";
}

std::optional<TrajectoryFormat> parseTrajectoryFormat(std::string_view name) {
  for (auto f : {TrajectoryFormat::kAuto, TrajectoryFormat::kTum, TrajectoryFormat::kKitti,
                 TrajectoryFormat::kKittiIndexed, TrajectoryFormat::kEuroc})
    if (toString(f) == name) return f;
  return std::nullopt;
}

TrajectoryFormat detectTrajectoryFormat(const std::filesystem::path& file) {
  LineReader r(file);
  if (r.nextData()) {
    const TrajectoryFormat f = formatFromFields(r.line);
    if (f != TrajectoryFormat::kAuto) return f;
    r.fail(
        fmt::format("cannot tell the trajectory format: {} columns (TUM has 8, KITTI 12 or "
                    "13, EuRoC is comma-separated)",
                    splitFields(r.line, false).size()));
  }
  const std::string ext = lower(file.extension().string());
  if (ext == ".csv") return TrajectoryFormat::kEuroc;
  if (ext == ".tum") return TrajectoryFormat::kTum;
  if (ext == ".kitti") return TrajectoryFormat::kKitti;
  throw IoError(file.string(), 0, "no poses in file and unknown extension: cannot tell the format");
}

std::vector<TimeNs> readTimesFile(const std::filesystem::path& file) {
  LineReader r(file);
  std::vector<TimeNs> stamps;
  while (r.nextData()) {
    const auto fields = splitFields(r.line, false);
    if (fields.size() != 1)
      r.fail(fmt::format("expected 1 time stamp, found {} columns", fields.size()));
    const auto t_ns = parseSecondsToNs(fields[0]);
    if (!t_ns) r.fail(fmt::format("'{}' is not a time stamp in seconds", fields[0]));
    if (!stamps.empty() && *t_ns <= stamps.back()) r.fail("time stamps are not increasing");
    stamps.push_back(*t_ns);
  }
  return stamps;
}

LoadedTrajectory readTrajectory(const std::filesystem::path& file,
                                const TrajectoryReadOptions& options) {
  TrajectoryFormat format = options.format;
  if (format == TrajectoryFormat::kAuto) {
    format = detectTrajectoryFormat(file);
  } else if (format == TrajectoryFormat::kKitti) {
    // "kitti" covers both KITTI variants; the column count of the first pose decides.
    LineReader probe(file);
    if (probe.nextData() && formatFromFields(probe.line) == TrajectoryFormat::kKittiIndexed)
      format = TrajectoryFormat::kKittiIndexed;
  }
  const bool is_kitti =
      format == TrajectoryFormat::kKitti || format == TrajectoryFormat::kKittiIndexed;
  if (!is_kitti && !options.kitti_times_file.empty())
    throw IoError(file.string(), 0, "a times file applies only to KITTI trajectories");

  LoadedTrajectory out;
  out.format = format;
  out.file = file;
  const std::size_t columns = expectedColumns(format);
  const bool commas = format == TrajectoryFormat::kEuroc;

  LineReader r(file);
  std::vector<int> line_numbers;
  while (r.nextData()) {
    const auto f = splitFields(r.line, commas);
    const bool bad_count = commas ? f.size() < columns : f.size() != columns;
    if (bad_count)
      r.fail(fmt::format("expected {}{} columns ({} format), found {}", commas ? "at least " : "",
                         columns, toString(format), f.size()));
    StampedPose pose;
    std::int64_t frame_id = static_cast<std::int64_t>(out.trajectory.size());
    switch (format) {
      case TrajectoryFormat::kTum: {
        const auto t_ns = parseSecondsToNs(f[0]);
        if (!t_ns) r.fail(fmt::format("column 1: '{}' is not a time stamp in seconds", f[0]));
        pose.t_ns = *t_ns;
        const Eigen::Vector3d t(parseNumber(r, f[1], 1), parseNumber(r, f[2], 2),
                                parseNumber(r, f[3], 3));
        const double qx = parseNumber(r, f[4], 4), qy = parseNumber(r, f[5], 5),
                     qz = parseNumber(r, f[6], 6), qw = parseNumber(r, f[7], 7);
        pose.T_w_b =
            SE3d(checkedQuaternion(r, qw, qx, qy, qz, options.quaternion_norm_tolerance), t);
        break;
      }
      case TrajectoryFormat::kEuroc: {
        TimeNs t_ns = 0;
        const auto [ptr, ec] = std::from_chars(f[0].data(), f[0].data() + f[0].size(), t_ns);
        if (ec != std::errc() || ptr != f[0].data() + f[0].size())
          r.fail(fmt::format("column 1: '{}' is not an integer time stamp in ns", f[0]));
        pose.t_ns = t_ns;
        const Eigen::Vector3d t(parseNumber(r, f[1], 1), parseNumber(r, f[2], 2),
                                parseNumber(r, f[3], 3));
        const double qw = parseNumber(r, f[4], 4), qx = parseNumber(r, f[5], 5),
                     qy = parseNumber(r, f[6], 6), qz = parseNumber(r, f[7], 7);
        for (std::size_t k = 8; k < f.size(); ++k) parseNumber(r, f[k], k);  // must be numbers
        pose.T_w_b =
            SE3d(checkedQuaternion(r, qw, qx, qy, qz, options.quaternion_norm_tolerance), t);
        break;
      }
      case TrajectoryFormat::kKitti:
        out.matrices.push_back(checkedMatrix(r, f, 0, options.rotation_tolerance));
        pose.T_w_b = SE3d::fromMatrix3x4(out.matrices.back());
        break;
      case TrajectoryFormat::kKittiIndexed: {
        const double id = parseNumber(r, f[0], 0);
        if (id < 0 || id != std::floor(id) || id > 1e15)
          r.fail(fmt::format("column 1: frame id '{}' is not a non-negative integer", f[0]));
        frame_id = static_cast<std::int64_t>(id);
        if (!out.frame_ids.empty() && frame_id <= out.frame_ids.back())
          r.fail(fmt::format("frame ids are not increasing ({} after {})", frame_id,
                             out.frame_ids.back()));
        out.matrices.push_back(checkedMatrix(r, f, 1, options.rotation_tolerance));
        pose.T_w_b = SE3d::fromMatrix3x4(out.matrices.back());
        break;
      }
      case TrajectoryFormat::kAuto:
        break;
    }
    if (!is_kitti && !out.trajectory.empty() && pose.t_ns == out.trajectory.poses.back().t_ns &&
        options.drop_duplicate_stamps) {
      if (out.num_duplicates_dropped++ == 0) out.first_duplicate_line = r.number;
      if (!out.matrices.empty()) out.matrices.pop_back();
      continue;
    }
    if (!is_kitti && !out.trajectory.empty() && pose.t_ns <= out.trajectory.poses.back().t_ns)
      r.fail(fmt::format("time stamps are not increasing ({} after {})", formatSecondsNs(pose.t_ns),
                         formatSecondsNs(out.trajectory.poses.back().t_ns)));
    out.frame_ids.push_back(frame_id);
    out.trajectory.poses.push_back(pose);
    line_numbers.push_back(r.number);
  }
  if (out.trajectory.empty()) throw IoError(file.string(), 0, "no poses in file");

  if (is_kitti) {
    if (!options.kitti_times_file.empty()) {
      const std::vector<TimeNs> stamps = readTimesFile(options.kitti_times_file);
      const std::int64_t last = out.frame_ids.back();
      if (static_cast<std::int64_t>(stamps.size()) <= last)
        throw IoError(options.kitti_times_file.string(), 0,
                      fmt::format("{} time stamps, but {} has frame {} (line {})", stamps.size(),
                                  file.string(), last, line_numbers.back()));
      for (std::size_t i = 0; i < out.trajectory.size(); ++i)
        out.trajectory.poses[i].t_ns = stamps[static_cast<std::size_t>(out.frame_ids[i])];
    } else {
      if (!(options.kitti_period_s > 0.0)) throw InvalidArgument("kitti_period_s must be positive");
      out.has_time_stamps = false;
      for (std::size_t i = 0; i < out.trajectory.size(); ++i)
        out.trajectory.poses[i].t_ns =
            secondsToNs(static_cast<double>(out.frame_ids[i]) * options.kitti_period_s);
    }
  }
  return out;
}

namespace {

TrajectoryFormat resolveWriteFormat(const std::filesystem::path& file, TrajectoryFormat format) {
  if (format != TrajectoryFormat::kAuto) return format;
  const std::string ext = lower(file.extension().string());
  return ext == ".csv"                      ? TrajectoryFormat::kEuroc
         : ext == ".kitti" || ext == ".txt" ? TrajectoryFormat::kKitti
                                            : TrajectoryFormat::kTum;
}

}  // namespace

TrajectoryWriter::TrajectoryWriter(const std::filesystem::path& file, TrajectoryFormat format,
                                   std::size_t flush_every)
    : file_(file),
      format_(resolveWriteFormat(file, format)),
      flush_every_(flush_every == 0 ? 1 : flush_every),
      out_(std::make_unique<std::ofstream>(openForWriting(file))) {
  if (format_ == TrajectoryFormat::kTum) *out_ << "# t[s] x y z qx qy qz qw\n";
  if (format_ == TrajectoryFormat::kEuroc)
    *out_ << "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
             "q_RS_y [], q_RS_z []\n";
  out_->flush();
  if (!*out_) throw IoError(file.string(), 0, "write failed");
}

TrajectoryWriter::~TrajectoryWriter() {
  if (out_) out_->flush();  // never throws from a destructor; close() reports errors
}

void TrajectoryWriter::write(const StampedPose& p, std::int64_t frame_id) {
  if (!out_) throw InvalidArgument("TrajectoryWriter::write after close()");
  std::ofstream& out = *out_;
  const Eigen::Vector3d& t = p.T_w_b.translation();
  const Eigen::Quaterniond& q = p.T_w_b.quaternion();
  switch (format_) {
    case TrajectoryFormat::kTum:
      out << fmt::format("{} {} {} {} {} {} {} {}\n", formatSecondsNs(p.t_ns), t.x(), t.y(), t.z(),
                         q.x(), q.y(), q.z(), q.w());
      break;
    case TrajectoryFormat::kEuroc:
      out << fmt::format("{},{},{},{},{},{},{},{}\n", p.t_ns, t.x(), t.y(), t.z(), q.w(), q.x(),
                         q.y(), q.z());
      break;
    case TrajectoryFormat::kKittiIndexed:
      out << (frame_id < 0 ? static_cast<std::int64_t>(rows_) : frame_id) << ' ';
      [[fallthrough]];
    case TrajectoryFormat::kKitti: {
      const Eigen::Matrix<double, 3, 4> M = p.T_w_b.matrix3x4();
      for (int row = 0; row < 3; ++row)
        for (int col = 0; col < 4; ++col)
          out << fmt::format("{}{}", M(row, col), row == 2 && col == 3 ? "\n" : " ");
      break;
    }
    case TrajectoryFormat::kAuto:
      break;
  }
  ++rows_;
  if (rows_ % flush_every_ == 0) out.flush();
  if (!out) throw IoError(file_.string(), 0, "write failed");
}

void TrajectoryWriter::close() {
  if (!out_) return;
  out_->flush();
  const bool ok = static_cast<bool>(*out_);
  out_->close();
  out_.reset();
  if (!ok) throw IoError(file_.string(), 0, "write failed");
}

void writeTrajectory(const std::filesystem::path& file, const Trajectory& trajectory,
                     TrajectoryFormat format, const std::vector<std::int64_t>& frame_ids) {
  if (!frame_ids.empty() && frame_ids.size() != trajectory.size())
    throw InvalidArgument("writeTrajectory: frame_ids must be empty or one per pose");
  TrajectoryWriter out(file, format, trajectory.size() + 1);
  for (std::size_t i = 0; i < trajectory.size(); ++i)
    out.write(trajectory[i], frame_ids.empty() ? static_cast<std::int64_t>(i) : frame_ids[i]);
  out.close();
}

}  // namespace agrivo
