#pragma once
// File access for the calibration commands: finding the images of a calibration set and
// reading them as 8-bit gray.

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace agrivo {

/// The image files of a calibration set, sorted by name. dir_or_glob is a folder (every file
/// with an image extension: png, jpg, jpeg, bmp, tif, tiff, pgm, ppm) or a shell pattern
/// ("calib/left*.jpg"; * ? [..] in the file-name part only). Throws IoError when the folder
/// does not exist or nothing matches.
std::vector<std::filesystem::path> listImageFiles(const std::string& dir_or_glob);

/// Reads an image as 8-bit single-channel gray (colour converted, 16-bit scaled down).
/// Throws IoError when the file is missing or not an image.
cv::Mat readGrayImage(const std::filesystem::path& path);

}  // namespace agrivo
