#pragma once
// Writes a simulated sequence as an ASL / EuRoC folder that openSequence() reads back:
//
//   DIR/cam0/data.csv                       "#timestamp [ns],filename", one row per written frame
//   DIR/cam0/data/<t_ns>.png                8-bit gray
//   DIR/cam0/sensor.yaml                    the written calibration (calibration error applied),
//                                           ground-referenced (body_frame: ground)
//   DIR/cam1/...                            the right camera of a stereo rig
//   DIR/state_groundtruth_estimate0/data.csv  T_w_b at every nominal frame instant (EuRoC CSV)
//   DIR/groundtruth.tum                     the same, TUM
//   DIR/scenario.yaml                       the resolved scenario: agrivo simulate
//   DIR/scenario.yaml
//                                           renders the same sequence again
//
// The calibration, the ground truth and scenario.yaml are written first; each frame's PNGs are
// written under a temporary name and renamed, then its data.csv rows are appended and flushed,
// so a run killed half-way leaves a readable sequence of complete frames.

#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "agrivo/io/calibration_io.h"
#include "agrivo/sim/sequence_sim.h"

namespace agrivo {

/// The sensor.yaml content of a simulated camera (ground-referenced, has_T_BS).
CameraCalibration toCameraCalibration(const sim::WrittenCamera& camera);

/// A FrameSink writing an ASL folder. Construction prepares the folder: existing cam0/, cam1/
/// and state_groundtruth_estimate0/ sub-folders of dir are removed first (stale frames would
/// otherwise mix in). Throws IoError naming the path on any file-system failure.
class AslWriter final : public sim::FrameSink {
 public:
  AslWriter(const std::filesystem::path& dir, const sim::SequenceSimulator& simulator);
  ~AslWriter() override;
  AslWriter(const AslWriter&) = delete;
  AslWriter& operator=(const AslWriter&) = delete;

  /// Writes the frame's PNGs and appends their data.csv rows (flushed).
  void consume(const sim::SimFrame& frame) override;

  std::size_t framesWritten() const { return frames_written_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::vector<std::string> camera_names_;
  std::vector<std::unique_ptr<std::ofstream>> csv_;
  std::size_t frames_written_ = 0;
};

/// Renders the simulator's sequence on `threads` threads into dir (AslWriter).
sim::RunSummary writeSimulatedSequence(const std::filesystem::path& dir,
                                       const sim::SequenceSimulator& simulator, int threads = 1);

}  // namespace agrivo
