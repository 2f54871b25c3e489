#pragma once
// Direct registration of a bird's-eye view of the ground in SE(2), for ground whose corners are
// too weak to track (sand, smooth concrete). Internal helper of the mono ground odometer.
//
// A rectangle of the ground in the vehicle frame (x from the nearest visible ground forward,
// y centred) is sampled on a grid of `resolution` metres through the flat-ground camera model
// (precomputed pixel maps: one bilinear remap per frame, in floating point, of the image
// low-passed against aliasing) and high-pass filtered (minus a box mean of highpass_m), which
// removes vignetting, exposure and soft shading. The current view is aligned to the keyframe's
// by inverse-compositional Gauss-Newton on the SE(2) pose T_kf_cur:
//   r(g) = B_cur(T_kf_cur^-1 g) - B_kf(g)  for the keyframe grid points g,
// with Huber weights (threshold 2 sigma of the residuals) and T <- exp(delta) T, where delta
// moves the keyframe's points: the Jacobian J = grad B_kf(g) d(exp(delta) g)/d delta is the
// keyframe's own and constant, so an iteration costs one bilinear sample of the current view
// and a weighted sum per point (the residual is exact, so the minimum is the same as with the
// current view's gradients). The gradients are Sobel's, which leave the sample's own noise out
// and keep the Jacobian's noise low (a noisy Jacobian shortens every step). Coarse to fine over
// the same grid: the first iterations use the quarter of the samples with the strongest
// gradients, the last ones all; converged when the step is a fraction of the estimate's own
// standard deviation. Only the samples with the strongest gradients may be kept
// (keep_fraction).

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/core/image_view.h"
#include "agrivo/geometry/se2.h"
#include "agrivo/geometry/se3.h"

namespace agrivo::mono {

struct BevResult {
  bool ok = false;
  SE2d T_kf_cur;             ///< pose of the current vehicle in the keyframe's vehicle frame
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity() * 1e6;  ///< of T_kf_cur (x, y, theta)
  double rms = 0.0;          ///< RMS grey residual of the inliers
  double overlap = 0.0;      ///< fraction of the keyframe grid seen in the current view
  double quality = 0.0;      ///< overlap x inlier fraction, in [0, 1]
  int pixels_valid = 0;      ///< grid points seen in both views
  int pixels_used = 0;       ///< ... with full weight (inliers)
  std::string message;       ///< why not ok
};

class BevRegistration {
 public:
  /// Sets up the grid and the pixel maps for a camera (the image size of `cam`).
  void configure(const Camera& cam, const SE3d& T_BS, double length_m, double width_m,
                 double resolution_m, double max_range_m, double highpass_m,
                 double keep_fraction = 1.0, double prefilter_sigma_px = 1.0);
  bool configured() const { return rows_ > 0; }
  /// Makes img the keyframe. False when the grid is not visible or the ground has no texture.
  bool setKeyframe(const ImageViewU8& img);
  /// Aligns img to the keyframe starting from T_init.
  BevResult align(const ImageViewU8& img, const SE2d& T_init, int iterations);

 private:
  void warp(const ImageViewU8& img, cv::Mat* out);

  int rows_ = 0, cols_ = 0;
  double res_ = 0.01, x_max_ = 0.0, y_max_ = 0.0;
  /// A grid point's bilinear tap in the low-passed image rectangle.
  struct Tap {
    std::int32_t offset = 0;  ///< of the cell's top-left pixel (row-major in src_roi_)
    float fx = 0.0f, fy = 0.0f;
  };
  std::vector<Tap> taps_;  ///< row-major over the grid
  cv::Mat valid_;        ///< CV_8U grid point visible
  cv::Mat cur_;
  cv::Mat roi_f_, roi_blur_, bev_, kf_bev_;  ///< warp buffers (reused)
  std::vector<float> row_sum_;               ///< ... the high-pass's box sums along rows,
  std::vector<double> prefix_, col_prefix_;  ///< ... prefix sums along a row, down the columns
  std::vector<std::size_t> box_lo_c_, box_hi_c_, box_lo_r_, box_hi_r_;  ///< box extents
  std::vector<double> box_inv_c_, box_inv_r_;                            ///< ... 1 / length
  /// The keyframe's samples, structure of arrays: grid row and column, high-passed value, and
  /// the residual's Jacobian (inverse compositional, constant) in (x, y, theta).
  struct Samples {
    std::vector<float> r, c, v, j0, j1, j2;
    std::size_t count = 0;  ///< samples before the padding
    std::size_t size() const { return v.size(); }
    void clear() { *this = Samples{}; }
    void push(float r_, float c_, float v_, float a, float b, float t) {
      r.push_back(r_), c.push_back(c_), v.push_back(v_), j0.push_back(a), j1.push_back(b), j2.push_back(t);
    }
    /// Pads to a multiple of 4 (the vector lanes) with samples outside any grid.
    void pad() {
      count = size();
      while (size() % 4 != 0) push(-1e4f, -1e4f, 0.0f, 0.0f, 0.0f, 0.0f);
    }
  };
  /// Sums of one Gauss-Newton iteration.
  struct Normal {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    double sse = 0.0, sse_in = 0.0;
    int n_valid = 0, n_in = 0;
  };
  /// One iteration's normal equations over the samples S, which lie at rows a0 + a1 r + a2 c
  /// and columns a3 + a4 r + a5 c of the current grid; Huber threshold thr.
  void accumulate(const Samples& S, const float (&a)[6], float thr, Normal* ne) const;

  Samples kf_;
  Samples kf_coarse_;             ///< the quarter with the strongest gradients (coarse stage)
  double keep_fraction_ = 1.0;         ///< fraction of the samples kept (strongest gradients)
  double prefilter_sigma_ = 1.0;       ///< Gaussian low-pass of the image before sampling (px)
  cv::Rect src_roi_;                   ///< image rectangle that the maps sample
  double kf_sigma_ = 0.0;
  int box_ = 15;  ///< high-pass box side (grid pixels, odd)
};

}  // namespace agrivo::mono
