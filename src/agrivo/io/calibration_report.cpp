#include "agrivo/io/calibration_report.h"

#include <fnmatch.h>

#include <algorithm>
#include <cctype>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "agrivo/core/error.h"

namespace agrivo {
namespace {

bool isImageExtension(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  for (const char* x : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"})
    if (e == x) return true;
  return false;
}

}  // namespace

std::vector<std::filesystem::path> listImageFiles(const std::string& dir_or_glob) {
  namespace fs = std::filesystem;
  std::vector<fs::path> out;
  std::error_code ec;
  const fs::path p(dir_or_glob);
  if (fs::is_directory(p, ec)) {
    for (const auto& e : fs::directory_iterator(p, ec))
      if (e.is_regular_file() && isImageExtension(e.path())) out.push_back(e.path());
    if (out.empty()) throw IoError(dir_or_glob, 0, "no image files (png, jpg, bmp, tif, pgm) in this folder");
  } else if (dir_or_glob.find_first_of("*?[") != std::string::npos) {
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    const std::string pattern = p.filename().string();
    if (dir.string().find_first_of("*?[") != std::string::npos)
      throw IoError(dir_or_glob, 0, "wildcards are only allowed in the file name, not in folders");
    if (!fs::is_directory(dir, ec)) throw IoError(dir.string(), 0, "folder does not exist");
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file() && ::fnmatch(pattern.c_str(), e.path().filename().c_str(), 0) == 0)
        out.push_back(e.path());
    if (out.empty()) throw IoError(dir_or_glob, 0, "no file matches this pattern");
  } else if (fs::is_regular_file(p, ec)) {
    out.push_back(p);
  } else {
    throw IoError(dir_or_glob, 0, "no such folder or file");
  }
  std::sort(out.begin(), out.end());
  return out;
}

cv::Mat readGrayImage(const std::filesystem::path& path) {
  cv::Mat m = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (m.empty()) throw IoError(path.string(), 0, "cannot read the image (missing or not an image)");
  if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
  else if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2GRAY);
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  else if (m.depth() != CV_8U) m.convertTo(m, CV_8U);
  return m;
}

}  // namespace agrivo
