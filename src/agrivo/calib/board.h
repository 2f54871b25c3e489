#pragma once
// Calibration targets and their detection in images.
//
// Board frame (OpenCV's object frame): origin at the first inner corner (chessboard) or the
// first circle centre, x along a row of `cols` points, y along a column of `rows` points,
// z = x cross y (into the board for a board seen from its printed side). Point (i, j) (column
// i, row j) is at (i s, j s, 0) for a chessboard or symmetric circle grid of pitch s, and at
// ((2 i + j mod 2) s, j s, 0) for an asymmetric circle grid (OpenCV's layout, s = half the
// diagonal spacing). Units: metres (whatever the square size is given in).
//
// Chessboard colours: the square diagonally outside point 0 (centred at (-s/2, -s/2)) is
// black, the square at board cell (i, j) (lower corner at (i s, j s)) is black when i + j is
// even. With cols and rows of different parity (9 x 6) the two ends of the board differ in
// colour, which fixes the 180-degree ambiguity of OpenCV's corner order; detectBoard()
// reorders the corners so that point 0 is always the corner with the black outer square.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "agrivo/core/image_view.h"

namespace agrivo::calib {

enum class BoardType {
  kChessboard,        ///< inner corners of a chessboard (findChessboardCorners + cornerSubPix)
  kCircles,           ///< symmetric grid of dark circles (findCirclesGrid)
  kAsymmetricCircles, ///< asymmetric grid of dark circles (findCirclesGrid)
  kCharuco,           ///< ChArUco board (needs OpenCV's aruco module, see charucoAvailable())
};

/// "chessboard", "circles", "acircles", "charuco".
std::string toString(BoardType type);
/// Parses the names of toString(BoardType); empty for anything else.
std::optional<BoardType> boardTypeFromString(const std::string& name);
/// True when this build has OpenCV's aruco module (opencv_contrib) and detects ChArUco boards.
bool charucoAvailable();

/// A calibration target.
struct BoardSpec {
  BoardType type = BoardType::kChessboard;
  /// Points per row: inner corners of a chessboard (9 for OpenCV's 9x6 sample board), circles
  /// of a grid; for ChArUco the number of squares along x.
  int cols = 9;
  /// Points per column (6 for the 9x6 board); for ChArUco the number of squares along y.
  int rows = 6;
  /// Edge of a square / pitch of the grid (m). The asymmetric grid's spacing as OpenCV's
  /// sample uses it (half the distance between circles of one row).
  double square_m = 0.025;
  /// ChArUco: edge of a marker (m), < square_m.
  double marker_m = 0.0;
  /// ChArUco: predefined aruco dictionary (cv::aruco::PREDEFINED_DICTIONARY_NAME, 0 =
  /// DICT_4X4_50).
  int dictionary = 0;

  /// True when the spec describes a usable board; otherwise *why says what is wrong.
  bool isValid(std::string* why = nullptr) const;
  /// Number of points of a complete detection ((cols-1)(rows-1) ChArUco corners).
  int pointCount() const;
  /// The board-frame coordinates of point k of a complete detection (see the file comment),
  /// in detection order; ChArUco: of corner id k.
  std::vector<Eigen::Vector3d> objectPoints() const;
  /// Parses "9x6" into cols, rows; throws InvalidArgument on anything else.
  static std::pair<int, int> parseSize(const std::string& text);
};

/// Options of detectBoard(). Defaults are those of OpenCV's calibration sample
/// (samples/cpp/calibration.cpp), which produced the stored OpenCV calibration results.
struct DetectionOptions {
  /// findChessboardCorners: CALIB_CB_ADAPTIVE_THRESH | CALIB_CB_NORMALIZE_IMAGE, and
  /// CALIB_CB_FAST_CHECK (a quick rejection of images without a board) when true.
  bool fast_check = true;
  /// Try cv::findChessboardCornersSB (sector-based, more robust to blur and
  /// perspective) when the classic detector finds nothing.
  bool fallback_sector_based = true;
  /// cornerSubPix half window (px): the search window is (2 w + 1)^2, 11 as in the sample.
  int subpix_half_window = 11;
  /// Shrink the half window to 0.4 x the smallest spacing between neighbouring corners, so
  /// that it never reaches the next corner of a small or distant board. OpenCV's sample does
  /// not (false reproduces its results); on its left02.jpg (21.7 px spacing) the fixed
  /// 11 px window pulls corners by up to ~2 px (view RMS 1.18 px instead of 0.17 px).
  bool subpix_limit_to_spacing = false;
  int subpix_max_iterations = 30;   ///< cornerSubPix iteration limit (sample: 30)
  /// cornerSubPix stops when a step is below this (px). 0.1 is what the calibration sample
  /// that produced OpenCV's stored left_intrinsics.yml used (EPS + MAX_ITER, 30, 0.1): with it
  /// the 13 real left images give that file's fx and RMS to four digits. OpenCV 4's sample
  /// uses 1e-4 (RMS 0.409 px there).
  double subpix_epsilon = 0.1;
  /// Reorder chessboard corners by square colour so that point 0 has the black outer square
  /// (see the file comment). Only possible for boards with cols, rows of different parity.
  bool canonical_order = true;
  bool Check(std::string* why) const;
};

/// What detectBoard() found in one image.
struct BoardDetection {
  bool found = false;  ///< a complete (or, for ChArUco, a usable partial) board was found
  /// Pixel positions of the points (px, pixel-centre convention of docs/conventions.md).
  std::vector<Eigen::Vector2d> image_points;
  /// Board-frame coordinates of each image point (m), same order.
  std::vector<Eigen::Vector3d> object_points;
  std::vector<int> ids;  ///< index of each point in BoardSpec::objectPoints()
  /// The order was fixed by the square colours (chessboard with mixed parity); false when the
  /// 180-degree ambiguity could not be resolved (equal parity or unclear colours).
  bool orientation_known = false;
  /// Smallest distance between neighbouring points in the image (px): small values mean a
  /// distant or very oblique board.
  double min_spacing_px = 0.0;
  int subpix_half_window = 0;  ///< cornerSubPix half window used (px); 0 when not refined
  /// The window reached beyond half the corner spacing (corners may be pulled towards their
  /// neighbours; see DetectionOptions::subpix_limit_to_spacing).
  bool subpix_window_too_large = false;
  std::string message;  ///< why nothing was found, or notes ("used the sector-based detector")
};

/// Detects the board in an 8-bit gray image. Never throws for an image without a board (found
/// = false and a message); throws InvalidArgument for an invalid spec, options or an empty
/// image, and when ChArUco is asked for in a build without aruco.
BoardDetection detectBoard(const ImageViewU8& image, const BoardSpec& spec,
                           const DetectionOptions& options = {});

}  // namespace agrivo::calib
