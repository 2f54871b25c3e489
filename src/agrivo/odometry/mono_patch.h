#pragma once
// Sub-pixel patch tracking for the mono ground odometer (internal helper, pixels only).
//
// Inverse-compositional Lucas-Kanade (Baker & Matthews 2004) of a square template of the
// keyframe, sampled in the current image through a fixed local affine map A (keyframe pixel
// offsets -> current pixel offsets, from the predicted ground motion) and a translation c that
// is estimated:  I(c + A o) ~ g T(o) + b  for the template offsets o in [-h, h]^2. Gain g and
// bias b are removed by normalising each sampled patch to the template's mean and spread, so
// exposure changes and soft shading do not bias the position. The template gradients and the
// 2 x 2 Gauss-Newton matrix are computed once per keyframe; each iteration costs one bilinear
// sample per template pixel, in one pass: the normalisation enters the sums in closed form
// (sum g e = gain (sum g s - mean sum g) - sum g T, and the same for the residual's square),
// so the samples s are summed as they are taken, four at a time (vector lanes).

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "agrivo/core/image_view.h"

namespace agrivo::mono {

/// A keyframe patch ready for tracking.
struct PatchTemplate {
  int half = 0;                ///< h: the patch is (2h + 1)^2 pixels
  int stride = 0;              ///< row length of the arrays: 2h + 1 rounded up to the 4 lanes
  std::vector<float> value;    ///< T(o) - mean, row-major over o (0 in the padding)
  std::vector<float> gx, gy;   ///< central-difference gradients of T (grey levels / px)
  std::vector<float> mask;     ///< 1 on the patch, 0 in the padding
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();      ///< sum grad grad^T (structure tensor)
  Eigen::Matrix2d H_inv = Eigen::Matrix2d::Zero();  ///< its inverse: the position covariance of
                                                    ///< the tracked patch per unit grey noise
  double spread = 0.0;         ///< standard deviation of T (grey levels)
  double sum_gx = 0.0, sum_gy = 0.0;        ///< sums over the patch of the gradients,
  double sum_gx_t = 0.0, sum_gy_t = 0.0;    ///< ... of the gradients times T,
  double sum_t2 = 0.0;                      ///< ... and of T^2
};

/// Builds the template centred on pixel (u, v) of img. False when the patch (with a one-pixel
/// margin for the gradients) leaves the image or has no texture (singular matrix).
bool makeTemplate(const ImageViewU8& img, int u, int v, int half, PatchTemplate* t);

/// Tracks the template into img starting at *c (updated in place). Returns the RMS grey-level
/// residual after gain/bias normalisation, or nullopt when the patch leaves the image, the
/// sampled patch is flat, or the iteration diverges (moves more than 2h + 1 px).
std::optional<double> trackPatch(const ImageViewU8& img, const PatchTemplate& t,
                                 const Eigen::Matrix2d& A, Eigen::Vector2d* c, int max_iterations,
                                 double epsilon_px);

}  // namespace agrivo::mono
