#pragma once
// Ground materials for the simulator: procedural (or photo-based) albedo and height over the
// world's ground plane, in metric units. A material is a pure function of (x, y, seed): any
// tile, in any order, on any thread, gives the same values, so scenes can be rendered on
// demand for any pose (closed-loop driving) without precomputing a bounded map.

#include <memory>
#include <string>
#include <vector>

namespace agrivo::sim {

/// A square tile request: texel (i, j) (i along x, j along y) has its centre at
/// (x0 + (i + 0.5) * texel_m, y0 + (j + 0.5) * texel_m) in world metres.
struct TileRequest {
  double x0 = 0.0;       ///< world x of the tile's lower corner (m)
  double y0 = 0.0;       ///< world y of the tile's lower corner (m)
  double texel_m = 1e-3; ///< texel edge length (m); coarser levels of a mip pyramid ask larger
  int n = 256;           ///< texels per side; outputs are n * n, row j = y, column i = x
  /// Whether the heights are read. false: only the albedo is (a terrain rendered as a plane),
  /// and a material may skip computing what adds only to the heights; the albedo must be the
  /// same either way.
  bool need_height = true;
};

/// A ground material. Values are *band-limited*: each output texel is the average of the
/// surface over that texel's square footprint (box filter), not a point sample, so that the
/// same function fills every level of a mip pyramid without aliasing.
class Material {
 public:
  virtual ~Material() = default;

  /// Short name ("tape_floor", "soil", ...).
  virtual std::string name() const = 0;

  /// Fills albedo (linear reflectance in [0, 1]) and height (m, world z up, 0 = the nominal
  /// ground level) for the tile; both arrays have req.n * req.n floats, index j * n + i.
  /// Thread-safe (const, no shared mutable state).
  virtual void fillTile(const TileRequest& req, float* albedo, float* height) const = 0;

  /// Finest texel size worth asking for (m): the size of the material's smallest detail / 2.
  virtual double finestTexel() const = 0;

  /// Bounds of height() over the whole plane (m), used to bound ray marching.
  virtual double minHeight() const = 0;
  virtual double maxHeight() const = 0;
};

using MaterialPtr = std::shared_ptr<const Material>;

}  // namespace agrivo::sim
