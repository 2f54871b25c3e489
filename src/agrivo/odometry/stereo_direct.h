#pragma once
// Direct refinement for the downward stereo odometer (default preset): a keyframe's
// high-gradient pixels, each with its own stereo depth, aligned photometrically with the
// current left image over the full camera motion (SE(3)) and an affine brightness change.
//
// Why: a window of the grid (31 px, ~25 mm on the ground) that holds a leaf and the soil
// under it has two depths, and its NCC shift and its stereo disparity weigh them differently
// (docs/odometry_stereo.md); here every point has its own depth from a small stereo window
// (9 px), and the points that a leaf edge or an occlusion makes wrong show up as large
// photometric residuals and lose their weight (Tukey).
//
// Keyframe: one point per cell (the strongest Sobel gradient above min_gradient), its
// disparity by ZNCC along the rectified row over a given range, refined to sub-pixel by a
// 1-D Lucas-Kanade with gain and bias; kept when the peak is high and unique and the window
// has texture along the row.
// Tracking: inverse-compositional Gauss-Newton over (twist of T_C_K, gain, bias), the
// Jacobians from the keyframe's gradients (constant), started from the window fit's motion.
// Internal to agrivo::odometry; pixels and geometry of the working (rectified) left camera.

#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <opencv2/core.hpp>
#include <array>
#include <cstdint>
#include <vector>

#include "agrivo/core/image_view.h"
#include "agrivo/geometry/se3.h"

namespace agrivo::stereo_detail {

struct DirectOptions {
  int cell_px = 8;              ///< one point per cell of this side (px)
  double min_gradient = 4.0;    ///< Sobel gradient magnitude a point needs (grey / px)
  int stereo_window = 9;        ///< side of the stereo ZNCC window (px, odd)
  double min_stereo_ncc = 0.85;  ///< ZNCC a point's disparity peak needs
  double min_peak_margin = 0.05;  ///< the best other local maximum must be this far below
  int iterations = 30;          ///< Gauss-Newton iterations at most
  double tukey_sigma = 4.685;   ///< Tukey cut-off in robust standard deviations of the residual
  double min_inlier_fraction = 0.5;  ///< of the points in view, with non-zero final weight
  int min_points = 100;         ///< points in view needed
  /// Gaussian blur (px) of both images before the photometric alignment (not the stereo):
  /// bilinear interpolation of a sharp texture smooths it by an amount that depends on the
  /// sub-pixel phase and so biases the shift; a band-limited image does not suffer it. 0: off.
  double smooth_sigma = 1.0;
  /// The alignment works on the image minus its Gaussian blur of this sigma (px): the slow
  /// brightness changes a point meets as it crosses the image (vignetting, shading), which a
  /// global gain cannot model, are removed. 0: off.
  double highpass_sigma = 6.0;
  /// Disparity prior (build with a motion from the previous keyframe): a new point's
  /// disparity is searched within the range of the previous keyframe's points that project
  /// into its tile of this side (px) or the 8 around it, widened by prior_margin_px; where
  /// none do (the new part of the view), within the range of the nearest such tiles up to two
  /// tiles out, widened twice as much; the whole range beyond, or where the peak lies on the
  /// prior range's edge. 0: off.
  int prior_tile_px = 32;
  double prior_margin_px = 4.0;  ///< widening of a tile's prior range on each side (px)
};

/// Median (the upper one of an even count; 0 for none), shared by the stereo odometer.
double median(std::vector<double> v);

/// Pixel (x, y) of the 8-bit image blurred by the k-tap kernel g along rows, then columns
/// (k odd, borders replicated), computed from the pixels around it alone: equal, to float
/// rounding, to that pixel of cv::sepFilter2D(g, g, BORDER_REPLICATE). k <= 63.
float blurredPixel(const ImageViewU8& img, const float* g, int k, int x, int y);
/// The four blurredPixel values at (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1) in that
/// order, bit for bit, with the shared horizontal sums computed once.
void blurredQuad(const ImageViewU8& img, const float* g, int k, int x, int y, std::array<float, 4>* out);

struct DirectGeometry {
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< working left camera (px)
  double cx1 = 0;                         ///< right camera's principal point column (px)
  double baseline = 0;                    ///< m
};

struct DirectTrackResult {
  bool ok = false;
  SE3d T_C_K;           ///< current camera <- keyframe camera
  int points_in_view = 0;
  int inliers = 0;      ///< points with a non-zero final weight
  int iterations = 0;
  double rms_grey = 0;  ///< weighted residual rms (grey levels)
  double gain = 1, bias = 0;
  /// Covariance of the final twist xi (rho, phi) of T_C_K <- T_C_K exp(-xi), i.e. of a
  /// perturbation exp(xi) applied to the keyframe camera's points (m, rad).
  Eigen::Matrix<double, 6, 6> cov_xi = Eigen::Matrix<double, 6, 6>::Identity();
};

class DirectKeyframe {
 public:
  /// Selects and triangulates the points of a rectified pair; disparities searched in
  /// [d_lo, d_hi] (px, without the principal-point offset). Returns the number of points.
  /// left_is_last_tracked: left is the image the last track() call aligned (with the same
  /// options), whose low-pass is reused instead of computed again.
  /// T_C_K_prior (optional): the new left camera <- this object's current keyframe camera;
  /// the current points, moved by it, give the disparity prior (DirectOptions::prior_tile_px).
  int build(const ImageViewU8& left, const ImageViewU8& right, const DirectGeometry& g, double d_lo,
            double d_hi, const DirectOptions& o, bool left_is_last_tracked = false,
            const SE3d* T_C_K_prior = nullptr);
  int size() const { return static_cast<int>(pts_.size()); }
  /// The range of the points' disparities (px, without the principal-point offset) as seen
  /// from a camera T_C_K (<- the keyframe's) with this geometry, over the points that project
  /// into a w x h image. False (lo, hi untouched) when fewer than min_points do.
  bool disparityRange(const SE3d& T_C_K, const DirectGeometry& g, int w, int h, int min_points,
                      double* lo, double* hi) const;
  void clear() { pts_.clear(); }
  /// Aligns the current left image, starting from T_C_K_init. (Not const: it reuses the
  /// object's work buffers, so one object serves one thread.)
  DirectTrackResult track(const ImageViewU8& current, const SE3d& T_C_K_init, const DirectOptions& o);
  /// The points in the keyframe camera frame (m).
  std::vector<Eigen::Vector3d> points() const;

 private:
  struct Point {
    Eigen::Vector3d P;           ///< keyframe camera frame (m)
    double intensity = 0;        ///< keyframe grey value at the pixel
    Eigen::Matrix<double, 6, 1> J;  ///< d I_K(pi(exp(xi) P)) / d xi at xi = 0
  };
  /// The blur's Gaussian for sigma (kept in work_).
  const std::vector<float>& kernel(double sigma);
  /// Calls f(u, v, d) for every point that projects inside a w x h image of camera T_C_K
  /// (<- the keyframe's): pixel and disparity (without the principal-point offset).
  template <class F>
  void forEachProjected(const SE3d& T_C_K, const DirectGeometry& g, int w, int h, F&& f) const;
  /// The disparity prior per tile of tile px (work_.prior_lo/hi/far) from the points seen
  /// from T_C_K; false when none is in view.
  bool priorFromPoints(const SE3d& T_C_K, const DirectGeometry& g, int w, int h, int tile);
  std::vector<Point> pts_;
  DirectGeometry g_;
  // Work buffers of build() and track(), kept between frames so that none allocates them.
  struct Work {
    cv::Mat image, small;  ///< the band-pass's stages: the blurred image and the reduced low-pass
    std::vector<float> kernel;      ///< the blur's Gaussian (of kernel_sigma)
    double kernel_sigma = 0.0;
    /// Per point: the pixel cell (y * width + x; -1: none yet) of the tracked image where
    /// point_blur holds its 2x2 blurred pixels (blurredPixel).
    std::vector<int> point_cell;
    std::vector<std::array<float, 4>> point_blur;
    std::vector<double> residual, abs_residual;
    Eigen::Matrix<double, Eigen::Dynamic, 8> A;  ///< the alignment's weighted Jacobian rows
    Eigen::VectorXd we;                          ///< and weighted residuals
    std::vector<char> in_view;
    std::vector<float> prior_lo, prior_hi, tile_lo, tile_hi;  ///< disparity prior per tile (px)
    std::vector<char> prior_far;  ///< the tile's prior comes from tiles further out
    std::vector<float> mag2, colmax;  ///< a row of cells' squared gradients, their column maxima
    struct Candidate {
      int u, v;   ///< the cell's strongest-gradient pixel
      bool seed;  ///< one of the cells matched first when there is no prior
    };
    std::vector<Candidate> candidates;
  } work_;
};

}  // namespace agrivo::stereo_detail
