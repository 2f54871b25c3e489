// ASL / EuRoC output of the simulator.

#include "agrivo/io/asl_writer.h"

#include <opencv2/imgcodecs.hpp>
#include <string>

#include "agrivo/core/error.h"
#include "agrivo/io/files.h"
#include "agrivo/io/scenario_io.h"
#include "agrivo/io/trajectory_io.h"

namespace agrivo {
namespace fs = std::filesystem;

namespace {

void removeTree(const fs::path& p) {
  std::error_code ec;
  if (!fs::exists(p, ec)) return;
  fs::remove_all(p, ec);
  if (ec) throw IoError(p.string(), 0, "cannot remove the old output: " + ec.message());
}

}  // namespace

CameraCalibration toCameraCalibration(const sim::WrittenCamera& c) {
  CameraCalibration out;
  out.name = c.name;
  out.camera = c.camera;
  out.T_BS = c.T_BS;
  out.has_T_BS = true;
  out.ground_referenced = true;
  out.rate_hz = c.rate_hz;
  out.format = CalibrationFormat::kSensorYaml;
  return out;
}

AslWriter::AslWriter(const fs::path& dir, const sim::SequenceSimulator& simulator) : dir_(dir) {
  std::error_code ec;
  if (fs::exists(dir_, ec) && !fs::is_directory(dir_, ec))
    throw IoError(dir_.string(), 0, "output exists and is not a folder");
  createFolders(dir_);
  const auto cams = simulator.writtenCalibrations();
  for (const auto& c : cams) removeTree(dir_ / c.name);
  removeTree(dir_ / "state_groundtruth_estimate0");
  for (const auto& c : cams) {
    const fs::path cam_dir = dir_ / c.name;
    createFolders(cam_dir / "data");
    writeSensorYaml(cam_dir / "sensor.yaml", toCameraCalibration(c));
    const fs::path csv = cam_dir / "data.csv";
    auto f = std::make_unique<std::ofstream>(openForWriting(csv, std::ios::binary));
    *f << "#timestamp [ns],filename\n";
    f->flush();
    if (!*f) throw IoError(csv.string(), 0, "write failed (disk full?)");
    csv_.push_back(std::move(f));
    camera_names_.push_back(c.name);
  }
  const Trajectory gt = simulator.groundTruth();
  createFolders(dir_ / "state_groundtruth_estimate0");
  writeTrajectory(dir_ / "state_groundtruth_estimate0" / "data.csv", gt, TrajectoryFormat::kEuroc);
  writeTrajectory(dir_ / "groundtruth.tum", gt, TrajectoryFormat::kTum);
  writeScenarioYaml(dir_ / "scenario.yaml", simulator.scenario());
}

AslWriter::~AslWriter() = default;

void AslWriter::consume(const sim::SimFrame& frame) {
  if (frame.images.size() != camera_names_.size())
    throw InvalidArgument("AslWriter: frame has " + std::to_string(frame.images.size()) +
                          " images, the rig " + std::to_string(camera_names_.size()) + " cameras");
  const std::string stem = std::to_string(frame.t_ns);
  for (std::size_t c = 0; c < camera_names_.size(); ++c) {
    const fs::path data = dir_ / camera_names_[c] / "data";
    const fs::path tmp = data / (stem + ".tmp.png");
    const fs::path final_path = data / (stem + ".png");
    bool ok = false;
    try {
      ok = cv::imwrite(tmp.string(), frame.images[c]);
    } catch (const cv::Exception& e) {
      throw IoError(tmp.string(), 0, std::string("cannot write image: ") + e.what());
    }
    if (!ok) throw IoError(tmp.string(), 0, "cannot write image (disk full or no permission?)");
    std::error_code ec;
    fs::rename(tmp, final_path, ec);
    if (ec)
      throw IoError(final_path.string(), 0, "cannot rename the written image: " + ec.message());
  }
  for (std::size_t c = 0; c < camera_names_.size(); ++c) {
    std::ofstream& f = *csv_[c];
    f << stem << ',' << stem << ".png\n";
    f.flush();
    if (!f)
      throw IoError((dir_ / camera_names_[c] / "data.csv").string(), 0,
                    "write failed (disk full?)");
  }
  ++frames_written_;
}

sim::RunSummary writeSimulatedSequence(const fs::path& dir, const sim::SequenceSimulator& simulator,
                                       int threads) {
  AslWriter writer(dir, simulator);
  return simulator.run(writer, threads);
}

}  // namespace agrivo
