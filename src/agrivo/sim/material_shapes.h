#pragma once
// Sharp-edged objects (tape marks, dots, stones, clods, leaves, grass blades) drawn over a
// ground with anti-aliased, texel-box coverage:
//  - axis-aligned rectangles: exact coverage (overlap_x * overlap_y / texel^2);
//  - ellipses: in the ellipse's own frame the texel square is rotated; it is replaced by the
//    axis-aligned square of the same size and centre (exact for axis-aligned ellipses and
//    area-preserving on average), scaled so the ellipse becomes a circle, and the
//    circle-rectangle intersection area is computed in closed form.
// Objects are generated per cell of a jittered grid from a hash of (seed, cell), so any tile
// can find the objects that reach it. Objects are composited in a fixed order (their key),
// texel by texel: A <- A (1 - c) + a c, H <- H (1 - c) + h c (coverage-weighted height).
// When a texel holds many objects (density * texel^2 > kMeanFieldStart) the exact drawing
// fades into the layer's expected (mean-field) coverage, albedo and height.

#include <cstdint>
#include <memory>
#include <vector>

#include "agrivo/sim/material.h"

namespace agrivo::sim {

/// One object of a shape layer.
struct Shape {
  double cx = 0.0;        ///< centre x (m)
  double cy = 0.0;        ///< centre y (m)
  double a = 0.01;        ///< ellipse semi-axis along u / rectangle half-width along x (m)
  double b = 0.01;        ///< ellipse semi-axis along v / rectangle half-height along y (m)
  double cos_t = 1.0;     ///< cos of the u axis angle to world x (-); rectangles: 1
  double sin_t = 0.0;     ///< sin of the u axis angle to world x (-); rectangles: 0
  bool rect = false;      ///< axis-aligned rectangle (else an ellipse)
  float albedo = 0.5f;    ///< linear albedo, or a factor on the albedo below if multiply
  bool multiply = false;  ///< albedo multiplies the albedo below (keeps its texture)
  float shade = 0.0f;     ///< albedo falls by this fraction from centre to rim (-)
  float height = 0.0f;    ///< height of the object's rim (m, world z)
  float dome = 0.0f;      ///< extra height at the centre (m): h = height + dome (1 - rho^2)
  double key = 0.0;       ///< compositing order: lower keys are drawn first (underneath)
  std::uint64_t id = 0;   ///< unique id (tie-break of key)
};

/// Texel-box coverage of shape s by the texel of edge t centred at (px, py), in [0, 1].
double shapeCoverage(const Shape& s, double px, double py, double t);

/// Area of the disc of radius r centred at the origin intersected with [x0,x1] x [y0,y1].
double circleRectArea(double x0, double x1, double y0, double y1, double r);

/// Expected effect of a layer, used at coarse texels. Compositing is affine in the values
/// below, so on average A_out = albedo_gain A_below + albedo_offset, and likewise for H.
struct LayerStats {
  double density = 0.0;        ///< objects per square metre (1/m^2)
  double albedo_gain = 1.0;    ///< mean d A_out / d A_below (-)
  double albedo_offset = 0.0;  ///< mean A_out over a black ground (-)
  double height_gain = 1.0;    ///< mean d H_out / d H_below (-)
  double height_offset = 0.0;  ///< mean H_out over a ground at height 0 (m)
};

/// A generator of objects on a jittered grid of rectangular cells.
class ShapeSource {
 public:
  virtual ~ShapeSource() = default;
  /// Cell size along x and y (m).
  virtual double cellX() const = 0;
  virtual double cellY() const = 0;
  /// Largest distance an object reaches outside its own cell (m).
  virtual double reach() const = 0;
  /// Appends the objects of cell (ci, cj) (covering [ci cellX, (ci+1) cellX) x ...).
  virtual void generate(std::int64_t ci, std::int64_t cj, std::vector<Shape>& out) const = 0;
  /// Bounds of the objects' heights (m).
  virtual double minObjectHeight() const = 0;
  virtual double maxObjectHeight() const = 0;
  /// Smallest object detail (m), for finestTexel().
  virtual double smallestDetail() const = 0;
};

/// Objects per texel at which the exact drawing starts fading into the mean field, and at
/// which it is fully replaced.
inline constexpr double kMeanFieldStart = 1.0;
inline constexpr double kMeanFieldEnd = 4.0;

/// Estimates a layer's statistics by drawing it (exactly) over a patch of about
/// cells x cells cells onto two constant grounds.
LayerStats estimateLayerStats(const ShapeSource& source, int cells = 8);

/// Composites the layer's objects over albedo / height (n * n each) for the tile.
void drawShapeLayer(const TileRequest& req, const ShapeSource& source, const LayerStats& stats,
                    float* albedo, float* height);

}  // namespace agrivo::sim
