#pragma once
// Internals shared by the sequence readers (asl_sequence.cpp, kitti_sequence.cpp, ...).
// Not part of the public API.

#include <cstddef>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "agrivo/io/sequence.h"

namespace agrivo::detail {

/// Decodes the frames of one layout. Called on the decoding thread only, with i = 0, 1, ...
class FrameDecoder {
 public:
  virtual ~FrameDecoder() = default;
  /// Number of frames to ask for (the decoder may end earlier by returning nullopt).
  virtual std::size_t size() const = 0;
  /// Frame i; nullopt at a premature end (video). Throws IoError for a bad frame.
  virtual std::optional<Frame> decode(std::size_t i) = 0;
};

/// One frame of an image-file sequence.
struct FileEntry {
  TimeNs t_ns = 0;              ///< time stamp (ns)
  std::filesystem::path left;   ///< left image file
  std::filesystem::path right;  ///< right image file; empty for mono
};

/// Decoder for sequences of image files (ASL, KITTI, folder).
std::unique_ptr<FrameDecoder> makeFileDecoder(std::vector<FileEntry> entries, int width, int height,
                                              bool check_size);

/// Reads an image as CV_8UC1 (colour converted, 16 bit scaled). Throws IoError naming the
/// file when it is missing or cannot be decoded, or (width > 0) when its size differs.
cv::Mat readGrayImage(const std::filesystem::path& file, int width, int height);

/// Size of an image without keeping it, or nullopt when it cannot be read.
std::optional<cv::Size> probeImageSize(const std::filesystem::path& file);

/// Fills info's missing_images from the entries, and checks the first readable left image
/// against (width, height): IoError when the size differs and width > 0.
void checkEntries(const std::vector<FileEntry>& entries, SequenceInfo* info);

/// Checks the calibration resolution against info->width/height (IoError naming the
/// calibration file when they differ).
void checkCalibrationSize(const CameraCalibration& calib, int width, int height,
                          const std::filesystem::path& image);

std::string_view trim(std::string_view s);
/// Parses a whole string as int64; nullopt on anything else.
std::optional<std::int64_t> parseInt64(std::string_view s);
bool isImageFile(const std::filesystem::path& p);
bool isVideoFile(const std::filesystem::path& p);
/// First existing path among candidates, or empty.
std::filesystem::path firstExisting(const std::vector<std::filesystem::path>& candidates);

std::unique_ptr<Sequence> openAsl(const std::filesystem::path& path, const SequenceOptions& o);
std::unique_ptr<Sequence> openKitti(const std::filesystem::path& path, const SequenceOptions& o);
std::unique_ptr<Sequence> openFolder(const std::filesystem::path& path, const SequenceOptions& o);
std::unique_ptr<Sequence> openVideo(const std::filesystem::path& path, const SequenceOptions& o);

/// For ASL: the folder holding cam0/data.csv (path itself or path/mav0), or empty.
std::filesystem::path aslBase(const std::filesystem::path& path);
bool isKittiFolder(const std::filesystem::path& path);

}  // namespace agrivo::detail
