// Board detection: OpenCV's chessboard / circle-grid / ChArUco detectors, sub-pixel corner
// refinement as in OpenCV's calibration sample, and the colour-based corner order.

#include "agrivo/calib/board.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "agrivo/calib/cv_convert.h"
#include "agrivo/core/error.h"

#ifdef AGRIVO_HAVE_ARUCO
#include <opencv2/aruco/charuco.hpp>
#endif

namespace agrivo::calib {

std::string toString(BoardType type) {
  switch (type) {
    case BoardType::kChessboard: return "chessboard";
    case BoardType::kCircles: return "circles";
    case BoardType::kAsymmetricCircles: return "acircles";
    case BoardType::kCharuco: return "charuco";
  }
  return "unknown";
}

std::optional<BoardType> boardTypeFromString(const std::string& name) {
  for (BoardType t : {BoardType::kChessboard, BoardType::kCircles, BoardType::kAsymmetricCircles,
                      BoardType::kCharuco})
    if (toString(t) == name) return t;
  return std::nullopt;
}

bool charucoAvailable() {
#ifdef AGRIVO_HAVE_ARUCO
  return true;
#else
  return false;
#endif
}

bool BoardSpec::isValid(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  const int min_size = type == BoardType::kCharuco ? 3 : 2;
  if (cols < min_size || rows < min_size)
    return fail("board size " + std::to_string(cols) + "x" + std::to_string(rows) +
                " is too small (at least " + std::to_string(min_size) + " per side)");
  if (cols > 200 || rows > 200) return fail("board size is implausibly large");
  if (!(square_m > 0.0) || !std::isfinite(square_m))
    return fail("square size must be positive, got " + std::to_string(square_m));
  if (type == BoardType::kCharuco && (!(marker_m > 0.0) || !(marker_m < square_m)))
    return fail("ChArUco marker size must be positive and smaller than the square");
  if (type == BoardType::kChessboard && cols == rows)
    return fail("a square chessboard (" + std::to_string(cols) + "x" + std::to_string(rows) +
                ") has no defined orientation; use one with different numbers of corners");
  return true;
}

int BoardSpec::pointCount() const {
  if (type == BoardType::kCharuco) return (cols - 1) * (rows - 1);
  return cols * rows;
}

std::vector<Eigen::Vector3d> BoardSpec::objectPoints() const {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(static_cast<std::size_t>(pointCount()));
  if (type == BoardType::kCharuco) {
    // aruco's CharucoBoard: corner id k = y (squaresX - 1) + x at ((x + 1) s, (y + 1) s).
    for (int j = 0; j < rows - 1; ++j)
      for (int i = 0; i < cols - 1; ++i) pts.emplace_back((i + 1) * square_m, (j + 1) * square_m, 0.0);
    return pts;
  }
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) {
      const double x = type == BoardType::kAsymmetricCircles ? (2 * i + j % 2) * square_m : i * square_m;
      pts.emplace_back(x, j * square_m, 0.0);
    }
  return pts;
}

std::pair<int, int> BoardSpec::parseSize(const std::string& text) {
  const auto x = text.find_first_of("xX");
  auto bad = [&] {
    return InvalidArgument("board size \"" + text + "\" is not COLSxROWS (e.g. 9x6: inner corners)");
  };
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) throw bad();
  try {
    std::size_t n1 = 0, n2 = 0;
    const int c = std::stoi(text.substr(0, x), &n1);
    const int r = std::stoi(text.substr(x + 1), &n2);
    if (n1 != x || n2 != text.size() - x - 1 || c <= 0 || r <= 0) throw bad();
    return {c, r};
  } catch (const std::logic_error&) {
    throw bad();
  }
}

bool DetectionOptions::Check(std::string* why) const {
  if (subpix_half_window < 1 || subpix_max_iterations < 1 || !(subpix_epsilon > 0.0)) {
    if (why) *why = "sub-pixel window, iterations and epsilon must be positive";
    return false;
  }
  return true;
}

namespace {

double minNeighbourSpacing(const std::vector<cv::Point2f>& pts, int cols, int rows) {
  double best = std::numeric_limits<double>::infinity();
  if (static_cast<int>(pts.size()) != cols * rows) return 0.0;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) {
      const cv::Point2f& p = pts[static_cast<std::size_t>(j * cols + i)];
      if (i + 1 < cols) best = std::min(best, cv::norm(p - pts[static_cast<std::size_t>(j * cols + i + 1)]));
      if (j + 1 < rows) best = std::min(best, cv::norm(p - pts[static_cast<std::size_t>((j + 1) * cols + i)]));
    }
  return best;
}

// Mean gray value of the chessboard cells of each parity, sampled at cell centres through the
// board-to-image homography. Returns false when the contrast is unclear.
bool evenCellsDark(const cv::Mat& gray, const std::vector<cv::Point2f>& pts, int cols, int rows,
                   bool* even_dark) {
  std::vector<cv::Point2f> board;
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < cols; ++i) board.emplace_back(static_cast<float>(i), static_cast<float>(j));
  const cv::Mat H = cv::findHomography(board, pts, 0);
  if (H.empty()) return false;
  std::vector<cv::Point2f> centres;
  std::vector<int> parity;
  for (int j = 0; j < rows - 1; ++j)
    for (int i = 0; i < cols - 1; ++i) {
      centres.emplace_back(static_cast<float>(i) + 0.5f, static_cast<float>(j) + 0.5f);
      parity.push_back((i + j) % 2);
    }
  std::vector<cv::Point2f> img;
  cv::perspectiveTransform(centres, img, H);
  double sum[2] = {0.0, 0.0};
  int n[2] = {0, 0};
  for (std::size_t k = 0; k < img.size(); ++k) {
    const int u = static_cast<int>(std::lround(img[k].x)), v = static_cast<int>(std::lround(img[k].y));
    if (u < 0 || v < 0 || u >= gray.cols || v >= gray.rows) continue;
    sum[parity[k]] += gray.at<std::uint8_t>(v, u);
    ++n[parity[k]];
  }
  if (n[0] == 0 || n[1] == 0) return false;
  const double m0 = sum[0] / n[0], m1 = sum[1] / n[1];
  if (std::abs(m0 - m1) < 10.0) return false;
  *even_dark = m0 < m1;
  return true;
}

}  // namespace

BoardDetection detectBoard(const ImageViewU8& image, const BoardSpec& spec,
                           const DetectionOptions& options) {
  std::string why;
  if (!spec.isValid(&why)) throw InvalidArgument("board: " + why);
  if (!options.Check(&why)) throw InvalidArgument("detection options: " + why);
  if (!image.valid()) throw InvalidArgument("detectBoard: empty image");
  const cv::Mat gray = toMat(image);
  BoardDetection det;
  std::vector<cv::Point2f> pts;
  const cv::Size size(spec.cols, spec.rows);

  if (spec.type == BoardType::kChessboard) {
    int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
    if (options.fast_check) flags |= cv::CALIB_CB_FAST_CHECK;
    bool ok = cv::findChessboardCorners(gray, size, pts, flags);
    bool subpix = ok;
    if (!ok && options.fallback_sector_based) {
      ok = cv::findChessboardCornersSB(gray, size, pts, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
      if (ok) det.message = "found by the sector-based detector (findChessboardCornersSB)";
    }
    if (!ok) {
      det.message = "no " + std::to_string(spec.cols) + "x" + std::to_string(spec.rows) +
                    " chessboard found (check --board: inner corners, COLSxROWS)";
      return det;
    }
    det.min_spacing_px = minNeighbourSpacing(pts, spec.cols, spec.rows);
    if (subpix) {
      const int limit = std::max(2, static_cast<int>(std::floor(0.4 * det.min_spacing_px)));
      const int w = options.subpix_limit_to_spacing ? std::min(options.subpix_half_window, limit)
                                                    : options.subpix_half_window;
      det.subpix_half_window = w;
      det.subpix_window_too_large = w + 1 > 0.5 * det.min_spacing_px;
      cv::cornerSubPix(gray, pts, cv::Size(w, w), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                        options.subpix_max_iterations, options.subpix_epsilon));
    }
    if (options.canonical_order && (spec.cols + spec.rows) % 2 == 1) {
      bool even_dark = true;
      if (evenCellsDark(gray, pts, spec.cols, spec.rows, &even_dark)) {
        det.orientation_known = true;
        if (!even_dark) std::reverse(pts.begin(), pts.end());
      }
    }
  } else if (spec.type == BoardType::kCircles || spec.type == BoardType::kAsymmetricCircles) {
    const int flags = spec.type == BoardType::kCircles ? cv::CALIB_CB_SYMMETRIC_GRID : cv::CALIB_CB_ASYMMETRIC_GRID;
    if (!cv::findCirclesGrid(gray, size, pts, flags)) {
      det.message = "no " + std::to_string(spec.cols) + "x" + std::to_string(spec.rows) + " " +
                    toString(spec.type) + " grid found";
      return det;
    }
    det.min_spacing_px = minNeighbourSpacing(pts, spec.cols, spec.rows);
  } else {
#ifdef AGRIVO_HAVE_ARUCO
    const auto dict = cv::aruco::getPredefinedDictionary(spec.dictionary);
    const auto board = cv::aruco::CharucoBoard::create(spec.cols, spec.rows, static_cast<float>(spec.square_m),
                                                       static_cast<float>(spec.marker_m), dict);
    std::vector<std::vector<cv::Point2f>> marker_corners;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(gray, dict, marker_corners, marker_ids);
    if (marker_ids.empty()) {
      det.message = "no aruco markers of the dictionary found";
      return det;
    }
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, board, pts, ids);
    if (pts.size() < 6) {
      det.message = "only " + std::to_string(pts.size()) + " ChArUco corners found (need 6)";
      return det;
    }
    const std::vector<Eigen::Vector3d> all = spec.objectPoints();
    det.found = true;
    det.orientation_known = true;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      det.image_points.emplace_back(pts[k].x, pts[k].y);
      det.ids.push_back(ids[k]);
      det.object_points.push_back(all[static_cast<std::size_t>(ids[k])]);
    }
    return det;
#else
    throw InvalidArgument(
        "ChArUco boards need OpenCV's aruco module (opencv_contrib), which this build lacks");
#endif
  }

  const std::vector<Eigen::Vector3d> all = spec.objectPoints();
  det.found = true;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    det.image_points.emplace_back(pts[k].x, pts[k].y);
    det.object_points.push_back(all[k]);
    det.ids.push_back(static_cast<int>(k));
  }
  return det;
}

}  // namespace agrivo::calib
