// ASL / EuRoC layout:
//   <root>/[mav0/]cam0/data.csv        "#timestamp [ns],filename" then "<t_ns>,<name>.png"
//   <root>/[mav0/]cam0/data/<name>.png
//   <root>/[mav0/]cam0/sensor.yaml
//   <root>/[mav0/]cam1/...              optional right camera
//   <root>/[mav0/]state_groundtruth_estimate0/data.csv   optional ground truth

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include "agrivo/core/error.h"
#include "agrivo/io/sequence_detail.h"

namespace agrivo::detail {
namespace fs = std::filesystem;

namespace {

struct CsvRow {
  TimeNs t_ns = 0;
  std::string filename;
  int line = 0;  // 1-based line in data.csv
};

std::vector<CsvRow> readAslCsv(const fs::path& csv) {
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw IoError(csv.string(), 0, "cannot open file for reading");
  std::vector<CsvRow> rows;
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string_view s = trim(raw);
    if (s.empty() || s.front() == '#') continue;
    const std::size_t comma = s.find(',');
    const std::optional<std::int64_t> t =
        comma == std::string_view::npos ? std::nullopt : parseInt64(s.substr(0, comma));
    const std::string_view name = comma == std::string_view::npos ? "" : trim(s.substr(comma + 1));
    if (!t || name.empty() || name.find(',') != std::string_view::npos)
      throw IoError(csv.string(), line,
                    "expected '<timestamp [ns]>,<filename>', got '" + std::string(s) + "'");
    if (!rows.empty() && *t <= rows.back().t_ns)
      throw IoError(csv.string(), line,
                    "time stamp " + std::to_string(*t) + " is not later than the one before (" +
                        std::to_string(rows.back().t_ns) + ", line " +
                        std::to_string(rows.back().line) + ")");
    rows.push_back({*t, std::string(name), line});
  }
  if (in.bad()) throw IoError(csv.string(), line, "read error");
  if (rows.empty()) throw IoError(csv.string(), 0, "no frames listed");
  return rows;
}

// True when an ASL state / pose CSV has at least one data row.
bool hasDataRows(const fs::path& csv) {
  std::ifstream in(csv);
  std::string raw;
  while (std::getline(in, raw)) {
    const std::string_view s = trim(raw);
    if (!s.empty() && s.front() != '#') return true;
  }
  return false;
}

fs::path findGroundTruth(const fs::path& root, const fs::path& base) {
  std::error_code ec;
  for (const char* sub : {"state_groundtruth_estimate0", "vicon0", "leica0"}) {
    const fs::path p = base / sub / "data.csv";
    if (fs::is_regular_file(p, ec) && hasDataRows(p)) return p;
  }
  // A trajectory file beside the data (e.g. groundtruth.txt, groundtruth_tum_first20.txt).
  for (const fs::path& dir : {root, base}) {
    std::vector<fs::path> found;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      const std::string ext = e.path().extension().string();
      if (e.is_regular_file(ec) && name.starts_with("groundtruth") &&
          (ext == ".txt" || ext == ".csv"))
        found.push_back(e.path());
    }
    std::sort(found.begin(), found.end());
    for (const fs::path& p : found)
      if (hasDataRows(p)) return p;
  }
  return {};
}

}  // namespace

std::unique_ptr<Sequence> openAsl(const fs::path& path, const SequenceOptions& o) {
  const fs::path base = aslBase(path);
  std::error_code ec;
  SequenceInfo info;
  info.kind = SequenceKind::kAsl;
  info.root = path;

  const fs::path cam0 = base / "cam0";
  const std::vector<CsvRow> rows0 = readAslCsv(cam0 / "data.csv");

  if (!o.calib.empty()) {
    info.cameras.push_back(readCameraCalibration(o.calib));
  } else {
    const fs::path yaml = cam0 / "sensor.yaml";
    if (!fs::is_regular_file(yaml, ec))
      throw IoError(yaml.string(), 0, "missing camera calibration (give a calibration file)");
    info.cameras.push_back(readCameraCalibration(yaml));
  }

  const fs::path cam1 = base / "cam1";
  const bool stereo = o.stereo && o.calib.empty() && fs::is_regular_file(cam1 / "data.csv", ec);
  std::vector<CsvRow> rows1;
  if (stereo) {
    rows1 = readAslCsv(cam1 / "data.csv");
    const fs::path yaml = cam1 / "sensor.yaml";
    if (!fs::is_regular_file(yaml, ec))
      throw IoError(yaml.string(), 0, "missing calibration of the right camera");
    info.cameras.push_back(readCameraCalibration(yaml));
    const Camera& a = info.cameras[0].camera;
    const Camera& b = info.cameras[1].camera;
    if (a.width != b.width || a.height != b.height)
      throw IoError(yaml.string(), 0, "right camera resolution differs from the left camera's");
    // Pair by row: every cam0 stamp needs the cam1 stamp of the same row.
    const std::size_t n = std::min(rows0.size(), rows1.size());
    for (std::size_t i = 0; i < n; ++i) {
      const TimeNs d = rows1[i].t_ns - rows0[i].t_ns;
      if (std::abs(d) > o.max_stereo_offset_ns)
        throw IoError((cam1 / "data.csv").string(), rows1[i].line,
                      "cam1 time stamp " + std::to_string(rows1[i].t_ns) +
                          " does not match cam0's " + std::to_string(rows0[i].t_ns) + " (line " +
                          std::to_string(rows0[i].line) + " of cam0/data.csv), offset " +
                          std::to_string(d) + " ns");
    }
    if (rows0.size() != rows1.size())
      throw IoError((cam1 / "data.csv").string(), 0,
                    "cam1 lists " + std::to_string(rows1.size()) + " frames, cam0 " +
                        std::to_string(rows0.size()));
  }

  std::vector<FileEntry> entries;
  std::vector<TimeNs> stamps;
  entries.reserve(rows0.size());
  for (std::size_t i = 0; i < rows0.size(); ++i) {
    FileEntry e;
    e.t_ns = rows0[i].t_ns;
    e.left = cam0 / "data" / rows0[i].filename;
    if (stereo) e.right = cam1 / "data" / rows1[i].filename;
    entries.push_back(std::move(e));
    stamps.push_back(rows0[i].t_ns);
  }
  info.width = info.cameras[0].camera.width;
  info.height = info.cameras[0].camera.height;
  info.frame_count = entries.size();
  summariseStamps(stamps, &info);
  checkEntries(entries, &info);
  for (const CameraCalibration& c : info.cameras)
    for (const std::string& w : c.warnings) info.warnings.push_back(c.source.string() + ": " + w);

  info.ground_truth_path = findGroundTruth(path, base);
  info.has_ground_truth = !info.ground_truth_path.empty();

  auto decoder = makeFileDecoder(std::move(entries), info.width, info.height, o.check_image_size);
  return std::make_unique<Sequence>(std::move(info), std::move(decoder), o.prefetch);
}

}  // namespace agrivo::detail
