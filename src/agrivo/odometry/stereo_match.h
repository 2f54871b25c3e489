#pragma once
// Window matching for the downward stereo odometer (seed 001, section II.B-C): zero-mean
// normalised cross correlation (NCC) of a square window over a search area, the validation
// gate that picks a peak, sub-pixel peaks by a paraboloid fit, and an optional Lucas-Kanade
// refinement. Pixels only: no geometry here. Internal to agrivo::odometry.
//
// Positions are those of the window's top-left pixel; a shift is match - template (px).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "agrivo/core/image_view.h"

namespace agrivo::stereo_detail {

/// NCC of a template against every top-left position (x0 + i, y0 + j), i < w, j < h.
struct NccSurface {
  int x0 = 0, y0 = 0;    ///< top-left position of surface cell (0, 0) in the search image
  int w = 0, h = 0;      ///< surface size (cells)
  std::vector<double> v;  ///< row-major NCC values in [-1, 1] (-2 where undefined: flat area)
  double at(int i, int j) const { return v[static_cast<std::size_t>(j) * w + i]; }
};

/// A square template cut from an image, with the sums NCC needs.
struct Template {
  int x = 0, y = 0, n = 0;      ///< top-left and size in the source image
  std::vector<std::uint8_t> t;  ///< n*n pixels, row-major
  double mean = 0.0;            ///< mean grey value
  double stddev = 0.0;          ///< standard deviation of the grey values
};

/// Cuts an n x n template at top-left (x, y); false when it does not fit in the image.
bool cutTemplate(const ImageViewU8& image, int x, int y, int n, Template* tpl);

/// NCC of tpl against img over top-left positions x0..x0+w-1, y0..y0+h-1 (clipped to the
/// image; the clipped area is returned in out). False when nothing of the area is valid.
bool nccSurface(const Template& tpl, const ImageViewU8& img, int x0, int y0, int w, int h,
                NccSurface* out);

/// Options of the validation gate (seed 001, II.C).
struct GateOptions {
  double range = 0.1;            ///< peaks within this NCC of the highest are candidates
  double distance_weight = 0.0;  ///< score = NCC - distance_weight * |pos - expected| (1/px)
};

/// An integer peak of a surface chosen by the gate.
struct IntPeak {
  bool valid = false;   ///< false when the surface had no defined value
  int i = 0, j = 0;     ///< cell of the chosen peak
  double value = -2.0;  ///< its NCC
  double second = -1.0; ///< NCC of the best other local maximum (-1 when none)
  int candidates = 0;   ///< local maxima that entered the gate
  bool at_border = false;  ///< the chosen cell lies on the surface border (motion may exceed it)
};

/// The validation gate: local maxima (3x3) within range of the highest enter; each scores
/// value - distance_weight * |cell - expected|; the best score wins. With no local maximum
/// (a bank or ramp leaving the area), the highest value. expected is in surface cells.
IntPeak selectPeak(const NccSurface& s, const Eigen::Vector2d& expected, const GateOptions& gate);

/// Sub-pixel peak by a least-squares paraboloid z = a + b x + c y + d x^2 + e x y + f y^2
/// over the 3x3 cells around (i, j). offset: peak - (i, j) (clamped to +-1); curvature:
/// A = -Hessian (positive definite at a proper peak); value: the paraboloid at the peak.
/// False at the border or where the fit is not a maximum (then offset = 0).
bool paraboloidPeak(const NccSurface& s, int i, int j, Eigen::Vector2d* offset,
                    Eigen::Matrix2d* curvature, double* value);

/// Lucas-Kanade (inverse compositional, translation, zero-mean and gain normalised)
/// refinement of a match: pos is the template's top-left position in img (sub-pixel), refined
/// in place; the gradient is the template's own (central differences, border pixels unused).
/// False when the window leaves img or the iteration diverges (pos unchanged then).
bool refineTranslation(const Template& tpl, const ImageViewU8& img, Eigen::Vector2d* pos,
                       int iterations);

}  // namespace agrivo::stereo_detail
