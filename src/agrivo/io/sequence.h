#pragma once
// Streamed image sequences: ASL/EuRoC folders, KITTI odometry folders, plain folders of
// images and video files, read frame by frame with a background thread decoding ahead into
// a bounded queue (frames are never loaded into memory all at once).
//
//   SequenceOptions opt;
//   std::unique_ptr<Sequence> seq = openSequence("/data/V1_01_easy", opt);
//   while (std::optional<Frame> f = seq->next()) use(f->t_ns, f->left, f->right);
//
// Errors. openSequence() throws IoError for everything it can check without decoding every
// image: unknown layout, bad calibration, a bad or truncated CSV row, non-increasing time
// stamps (naming file and line), cam0/cam1 stamp mismatch, a first image whose size differs
// from the calibration. next() throws IoError for a frame whose image is missing, corrupt or
// of the wrong size; the frames before it have been delivered, and the sequence stays usable:
// the next call to next() returns the frame after the bad one.

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "agrivo/core/time.h"
#include "agrivo/io/calibration_io.h"

namespace agrivo {

/// The layout of a sequence on disk.
enum class SequenceKind {
  kAsl,     ///< ASL / EuRoC: [mav0/]cam0/data.csv, cam0/data/*.png, cam0/sensor.yaml, [cam1/]
  kKitti,   ///< KITTI odometry: image_0/, [image_1/], calib.txt, times.txt
  kFolder,  ///< a plain folder of images plus a calibration file
  kVideo,   ///< a video file (cv::VideoCapture) plus a calibration file
};

/// "asl", "kitti", "folder", "video".
std::string toString(SequenceKind kind);

/// Where the time stamps of a plain image folder come from.
enum class FolderStamps {
  kAuto,         ///< from rate_hz when given, else from numeric file names (see below)
  kRate,         ///< frame i at i / rate_hz (rate_hz required)
  kNanoseconds,  ///< file name stem is an integer time stamp in ns ("1403715273262142976.png")
  kSeconds,      ///< file name stem is a decimal time in seconds ("1403715273.262142976.png")
};

struct SequenceOptions {
  /// Calibration file (any format readCameraCalibration() reads). Required for video and
  /// folder sequences that need a camera; for ASL and KITTI it replaces the left camera's
  /// calibration (mono). Empty: none.
  std::filesystem::path calib;
  /// Frame rate (Hz) for folders without stamped file names, or to override a video's fps.
  /// 0: not given.
  double rate_hz = 0.0;
  /// How a plain folder's time stamps are found.
  FolderStamps folder_stamps = FolderStamps::kAuto;
  /// Number of frames the background thread decodes ahead (>= 1).
  std::size_t prefetch = 4;
  /// Read the right camera (ASL cam1, KITTI image_1) when there is one.
  bool stereo = true;
  /// Largest |t_cam0 - t_cam1| (ns) accepted for a stereo pair.
  TimeNs max_stereo_offset_ns = 0;
  /// Check every image's size against the calibration's resolution.
  bool check_image_size = true;
  /// KITTI: the camera mounting YAML (height_m, pitch_deg, roll_deg). Empty: use
  /// kitti_extrinsics.yaml beside calib.txt when it exists.
  std::filesystem::path kitti_extrinsics;
  /// KITTI: camera height above the road (m); overrides the YAML when set.
  std::optional<double> camera_height_m;
  /// KITTI: camera pitch below the horizon (deg); overrides the YAML when set (used only
  /// when a height is known, from the YAML or camera_height_m).
  std::optional<double> camera_pitch_deg;
  /// KITTI: camera roll (deg); overrides the YAML when set (used only with a height).
  std::optional<double> camera_roll_deg;

  /// True when the options are usable; otherwise *why says what is wrong.
  bool isValid(std::string* why = nullptr) const;
};

/// A jump in the time stamps: the step into frame `index` is more than 1.5 x the median.
struct StampGap {
  std::size_t index = 0;  ///< frame after the gap
  TimeNs dt_ns = 0;       ///< t[index] - t[index - 1] (ns)
};

/// What a sequence holds, known before any frame is decoded.
struct SequenceInfo {
  SequenceKind kind = SequenceKind::kFolder;  ///< layout on disk
  std::filesystem::path root;                 ///< folder (or video file) that was opened
  /// Camera calibrations: none (folder / video without calibration), one (mono) or two
  /// (stereo: left, right).
  std::vector<CameraCalibration> cameras;
  int width = 0;                            ///< image width (px)
  int height = 0;                           ///< image height (px)
  std::size_t frame_count = 0;              ///< number of frames (for video: as the container says)
  TimeNs first_stamp_ns = 0;                ///< time stamp of the first frame (ns)
  TimeNs last_stamp_ns = 0;                 ///< time stamp of the last frame (ns)
  TimeNs median_dt_ns = 0;                  ///< median step between frames (ns); 0 for < 2 frames
  double rate_hz = 0.0;                     ///< nominal rate, 1 / median step (Hz); 0 when unknown
  std::vector<StampGap> gaps;               ///< steps longer than 1.5 x the median
  bool has_ground_truth = false;            ///< a ground-truth file was found
  std::filesystem::path ground_truth_path;  ///< that file (ASL data.csv, TUM or KITTI poses)
  /// Images listed by the sequence but missing on disk (next() throws for these frames).
  std::vector<std::filesystem::path> missing_images;
  /// Notes that are not errors (unknown KITTI camera height, dropped coefficients, ...).
  std::vector<std::string> warnings;

  bool stereo() const { return cameras.size() == 2; }
  /// last - first stamp (s).
  double durationSeconds() const;
};

/// One decoded frame.
struct Frame {
  std::size_t index = 0;             ///< 0-based frame number in the sequence
  TimeNs t_ns = 0;                   ///< time stamp (ns)
  cv::Mat left;                      ///< left (or only) image, CV_8UC1
  cv::Mat right;                     ///< right image, CV_8UC1; empty for mono
  std::filesystem::path left_path;   ///< file of the left image (the video for video)
  std::filesystem::path right_path;  ///< file of the right image; empty for mono
};

namespace detail {
class FrameDecoder;  // sequence_detail.h: decodes frame i of one layout
}  // namespace detail

/// A sequence opened for streaming (made by openSequence()). Not copyable; one consumer
/// thread. The destructor stops and joins the decoding thread.
class Sequence {
 public:
  Sequence(SequenceInfo info, std::unique_ptr<detail::FrameDecoder> decoder, std::size_t prefetch);
  ~Sequence();
  Sequence(const Sequence&) = delete;
  Sequence& operator=(const Sequence&) = delete;

  const SequenceInfo& info() const { return info_; }

  /// The next frame, or nullopt at the end. Throws IoError for a frame that cannot be read
  /// (see the header comment); calling next() again continues with the following frame.
  /// The decoding thread starts on the first call.
  std::optional<Frame> next();

 private:
  struct State;
  void run();
  SequenceInfo info_;
  std::unique_ptr<detail::FrameDecoder> decoder_;
  std::size_t prefetch_ = 4;
  std::unique_ptr<State> state_;
};

/// Opens a sequence: path is an ASL/EuRoC folder (or its mav0/), a KITTI odometry folder,
/// a folder of images (options.calib optional), or a video file. Throws IoError (bad or
/// unknown content) or InvalidArgument (bad options).
std::unique_ptr<Sequence> openSequence(const std::filesystem::path& path,
                                       const SequenceOptions& options = {});

/// The layout openSequence() would use for path, or nullopt when it recognises none.
std::optional<SequenceKind> detectSequenceKind(const std::filesystem::path& path);

/// Median step and the gaps (> 1.5 x median) of a list of stamps; fills the stamp fields of
/// info (first, last, median, rate, gaps, frame_count stays as it is).
void summariseStamps(const std::vector<TimeNs>& stamps, SequenceInfo* info);

}  // namespace agrivo
