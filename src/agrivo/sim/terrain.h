#pragma once
// Terrain: a Material made renderable. Lazily generated, cached, mip-mapped tiles of albedo
// and height, so a frame can be rendered for any pose on demand (closed loop), over an
// unbounded ground, with texture filtering matched to each sample's footprint.
//
// Level L has texels of size finest_texel * 2^L; the material fills every level directly
// (its values are box-filtered by contract), so no level is derived from another.

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "agrivo/sim/material.h"

namespace agrivo::sim {

struct TerrainOptions {
  int tile_texels = 128;         ///< texels per tile side
  double finest_texel_m = 0.0;   ///< texel size of level 0 (m); 0 = the material's finestTexel()
  int levels = 14;               ///< number of mip levels (level L texel = finest * 2^L)
  std::size_t max_tiles = 6000;  ///< cache size that triggers eviction of tiles unused lately
  int keep_epochs = 2;           ///< an evicted tile was unused for at least this many epochs
  /// Relief (max - min height) up to which the terrain is rendered as a plane at flatHeight():
  /// 0.5 mm moves a point seen from 0.45 m by 0.1 % of its distance, far below what the
  /// odometers resolve, and saves the ray march (tape, paint and dust have some relief).
  double flat_relief_m = 0.5e-3;
  bool Check(std::string* why) const;
};

class Terrain {
 public:
  struct Tile {
    std::vector<float> albedo;  ///< n * n, index j * n + i
    std::vector<float> height;  ///< n * n (m)
    std::atomic<std::uint64_t> last_epoch{0};
  };

  Terrain(MaterialPtr material, TerrainOptions options = {});

  const Material& material() const { return *material_; }
  const TerrainOptions& options() const { return options_; }
  double finestTexel() const { return texel0_; }
  double minHeight() const { return material_->minHeight(); }
  double maxHeight() const { return material_->maxHeight(); }
  /// True when the relief is at most options().flat_relief_m: rendered as a plane.
  bool isFlat() const { return maxHeight() - minHeight() <= options_.flat_relief_m; }
  /// Height of that plane: the nominal ground level 0 clamped into [minHeight, maxHeight].
  double flatHeight() const { return std::clamp(0.0, minHeight(), maxHeight()); }

  /// Marks the start of a new frame; evicts tiles unused for a while when the cache is full.
  /// Call between frames, not while another thread renders.
  void beginEpoch();
  std::size_t cachedTiles() const;

  /// Fetches (generating on first use) the tile (ix, iy) of a level. Thread-safe.
  std::shared_ptr<const Tile> tile(int level, std::int64_t ix, std::int64_t iy) const;

  /// A per-thread, per-frame accessor with a small direct-mapped tile cache: most lookups
  /// take no lock. Not thread-safe itself: make one per rendering thread.
  class Sampler {
   public:
    explicit Sampler(const Terrain& terrain);
    /// Albedo averaged over a square footprint of side footprint_m centred at (x, y):
    /// trilinear filtering between the two mip levels around the footprint.
    float albedo(double x, double y, double footprint_m);
    /// Height (m) by bilinear interpolation at a level (0 = finest).
    float height(double x, double y, int level = 0);
    /// Unit surface normal (world, z up) from the height gradient at the given scale (m).
    Eigen::Vector3d normal(double x, double y, double scale_m);
    /// Level whose texel best matches a footprint (fractional).
    double levelFor(double footprint_m) const;

   private:
    struct Slot {
      int level = -1;
      std::int64_t ix = 0, iy = 0;
      std::shared_ptr<const Tile> tile;
    };
    const Tile& fetch(int level, std::int64_t ix, std::int64_t iy);
    /// Bilinear sample of one channel (0 albedo, 1 height) at a level.
    float bilinear(int level, double x, double y, int channel);

    const Terrain& terrain_;
    std::vector<Slot> slots_;
  };

 private:
  struct Key {
    int level;
    std::int64_t ix, iy;
    bool operator==(const Key& o) const { return level == o.level && ix == o.ix && iy == o.iy; }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const;
  };

  MaterialPtr material_;
  TerrainOptions options_;
  double texel0_ = 1e-3;
  mutable std::mutex mutex_;
  mutable std::unordered_map<Key, std::shared_ptr<Tile>, KeyHash> tiles_;
  std::atomic<std::uint64_t> epoch_{1};
};

}  // namespace agrivo::sim
