#pragma once
// Reading and writing trajectories in the formats of the evaluation tools and data sets:
//
//   TUM          "t x y z qx qy qz qw", t in seconds (evo, TUM RGB-D); '#' starts a comment.
//   KITTI        12 numbers per line, the 3x4 row-major [R|t] of T_w_b; line k is frame k.
//   KITTI + id   13 numbers per line, "frame_id [R|t]" (kitti-odom-eval's first format:
//                frames may be missing, e.g. a monocular estimate that starts at frame 2).
//   EuRoC        ASL ground-truth CSV "#timestamp, p_RS_R_x, p_RS_R_y, p_RS_R_z, q_RS_w,
//                q_RS_x, q_RS_y, q_RS_z, ..." with ns stamps; the quaternion is w first and
//                any columns after the 8th (velocity, biases) are ignored.
//
// KITTI files carry no time: pose k gets the stamp of line k of a times file (seconds, one
// per line, as KITTI's times.txt) when one is given, otherwise k * nominal_period_s.
// Every problem with a file throws agrivo::IoError naming the file and the line.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "agrivo/core/time.h"
#include "agrivo/geometry/trajectory.h"

namespace agrivo {

enum class TrajectoryFormat {
  kAuto,          ///< detect from the content (column count, commas) and the extension
  kTum,           ///< t x y z qx qy qz qw
  kKitti,         ///< 12 numbers: 3x4 [R|t], line k = frame k
  kKittiIndexed,  ///< 13 numbers: frame_id followed by the 3x4 [R|t]
  kEuroc,         ///< ASL CSV: t_ns, p_x, p_y, p_z, q_w, q_x, q_y, q_z[, ...]
};

/// "auto", "tum", "kitti", "kitti-indexed", "euroc".
std::string toString(TrajectoryFormat format);
/// Inverse of toString(); "kitti" also accepts 13-column files when reading. nullopt if unknown.
std::optional<TrajectoryFormat> parseTrajectoryFormat(std::string_view name);

struct TrajectoryReadOptions {
  TrajectoryFormat format = TrajectoryFormat::kAuto;  ///< kAuto: detect; otherwise enforce
  std::filesystem::path kitti_times_file;   ///< KITTI only: stamps (s, one per frame); empty: none
  double kitti_period_s = 0.1;              ///< KITTI without times file: stamp = frame * period
  double quaternion_norm_tolerance = 1e-2;  ///< reject quaternions with |norm - 1| above this
  double rotation_tolerance = 1e-2;         ///< KITTI: reject R with max |R^T R - I| above this
  /// A pose with the same stamp as the one before (TUM fr2/desk ground truth has one):
  /// true: dropped (the first is kept, counted in LoadedTrajectory); false: an IoError.
  /// Decreasing stamps are always an IoError.
  bool drop_duplicate_stamps = true;
};

/// A trajectory read from a file, with what was learnt on the way.
struct LoadedTrajectory {
  Trajectory trajectory;  ///< the poses, in file order (stamps increasing)
  TrajectoryFormat format = TrajectoryFormat::kTum;  ///< the format actually read
  std::vector<std::int64_t> frame_ids;  ///< KITTI: frame of each pose; others: 0, 1, 2, ...
  bool has_time_stamps = true;  ///< false for KITTI without times file (nominal period used)
  /// KITTI: each pose's 3x4 [R|t] exactly as in the file. `trajectory` holds R re-orthonormalised
  /// (nearest rotation); the peers' tools (evo, kitti-odom-eval) compute on these raw values.
  std::vector<Eigen::Matrix<double, 3, 4>> matrices;
  std::filesystem::path file;              ///< the file read
  std::size_t num_duplicates_dropped = 0;  ///< poses dropped for a repeated stamp
  int first_duplicate_line = 0;            ///< line of the first of them (0: none)
};

/// Detects the format of a trajectory file from its first data line (commas: EuRoC; 8
/// columns: TUM; 12: KITTI; 13: KITTI with frame ids), falling back on the extension
/// (.csv EuRoC, .tum TUM, .kitti KITTI) for an empty file. Throws IoError if undecidable.
TrajectoryFormat detectTrajectoryFormat(const std::filesystem::path& file);

/// Reads a trajectory. Throws IoError(file, line, ...) for a missing file, a wrong column
/// count, a non-numeric or non-finite value, a zero or non-unit quaternion, a non-rotation
/// matrix, decreasing (or, unless dropped, repeated) time stamps, non-increasing frame ids,
/// or a file without poses.
LoadedTrajectory readTrajectory(const std::filesystem::path& file,
                                const TrajectoryReadOptions& options = {});

/// Reads a times file: one stamp in seconds per non-empty, non-comment line.
std::vector<TimeNs> readTimesFile(const std::filesystem::path& file);

/// Writes a trajectory. TUM: stamps with all nine ns digits; EuRoC: integer ns; KITTI: the
/// 3x4 [R|t] only (stamps are lost); KITTI indexed: frame_ids (or 0, 1, ... when empty)
/// before each pose. Values are written with the shortest text that reads back exactly.
/// Throws IoError when the file cannot be written.
void writeTrajectory(const std::filesystem::path& file, const Trajectory& trajectory,
                     TrajectoryFormat format, const std::vector<std::int64_t>& frame_ids = {});

/// Writes a trajectory pose by pose, as writeTrajectory() does at once (same formats, same
/// text), for a run that produces poses as it goes: each row is flushed to the file when it is
/// written (every flush_every rows), so a run that is killed keeps the rows written so far.
///
///   TrajectoryWriter out("run.tum");             // format from the extension, as writeTrajectory
///   for (...) out.write({t_ns, T_w_b});
///   out.close();                                  // throws IoError when a write failed
class TrajectoryWriter {
 public:
  /// Opens (truncates) the file and writes the header line. kAuto: from the extension.
  /// Throws IoError when the file cannot be opened.
  explicit TrajectoryWriter(const std::filesystem::path& file,
                            TrajectoryFormat format = TrajectoryFormat::kAuto,
                            std::size_t flush_every = 1);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  /// Appends one pose. frame_id is used by kKittiIndexed (the row number when negative).
  /// Throws IoError when the write fails (disk full, ...).
  void write(const StampedPose& pose, std::int64_t frame_id = -1);
  /// Flushes and closes the file; throws IoError when a write failed. Idempotent.
  void close();
  std::size_t rows() const { return rows_; }  ///< poses written
  TrajectoryFormat format() const { return format_; }
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  TrajectoryFormat format_;
  std::size_t flush_every_;
  std::size_t rows_ = 0;
  std::unique_ptr<std::ofstream> out_;
};

}  // namespace agrivo
