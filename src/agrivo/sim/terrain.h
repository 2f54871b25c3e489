#pragma once
// Terrain: a Material made renderable. Lazily generated, cached, mip-mapped tiles of albedo
// and height, so a frame can be rendered for any pose on demand (closed loop), over an
// unbounded ground, with texture filtering matched to each sample's footprint.
//
// Level L has texels of size finest_texel * 2^L; the material fills every level directly
// (its values are box-filtered by contract), so no level is derived from another; only the
// coarser partner of a trilinear blend, stored beside each texel, is the 2x2 box average of
// the finer level's texels (see Tile::albedo).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "agrivo/sim/material.h"

namespace agrivo::sim {

struct TerrainOptions {
  int tile_texels = 128;         ///< texels per tile side (a power of two)
  double finest_texel_m = 0.0;   ///< texel size of level 0 (m); 0 = the material's finestTexel()
  int levels = 14;               ///< number of mip levels (level L texel = finest * 2^L)
  std::size_t max_tiles = 6000;  ///< cache size that triggers eviction of tiles unused lately
  int keep_epochs = 2;           ///< an evicted tile was unused for at least this many epochs
  /// Relief (max - min height) up to which the terrain is rendered as a plane at flatHeight():
  /// 1 mm moves a point seen from 0.45 m by 0.2 % of its distance, far below what the
  /// odometers resolve, and saves the ray march (tape, paint and dust have some relief).
  double flat_relief_m = 1e-3;
  bool Check(std::string* why) const;
};

class Terrain {
 public:
  /// Texels per side of a height block whose maximum is kept for skipping empty space in
  /// the ray march.
  static constexpr int kBlock = 8;
  /// A tile stores (n + 1) x (n + 1) texels: its own n x n plus the first row and column of
  /// its neighbours, so that every bilinear lookup inside the tile reads only this tile.
  /// Texels are stored column by column (x-major, index i * (n + 1) + j): a camera looking
  /// along the vehicle's x axis sweeps each image row across y, so consecutive samples read
  /// neighbouring floats of the same two columns instead of a new pair of rows each.
  struct Tile {
    /// 2 (n + 1)^2: for texel (i, j), at index 2 (i * (n + 1) + j), its albedo, then the
    /// next coarser level's albedo interpolated (bilinearly) at this texel's centre, with the
    /// coarser texels taken as 2x2 box averages of this level's; so one bilinear lookup gives
    /// both levels of a trilinear blend. (Interpolating that again between this level's
    /// texel centres reproduces the coarser level's bilinear surface exactly where a cell
    /// lies inside one coarse cell, and smooths its kink where a cell straddles a coarse
    /// texel centre.) The coarsest level repeats its own value.
    std::vector<float> albedo;
    std::vector<float> height;     ///< (n + 1)^2 (m), texel (i, j) at index i * (n + 1) + j;
                                   ///< empty for a flat terrain (never read)
    std::vector<float> block_max;  ///< (n / kBlock)^2: max height of the bilinear surface over
                                   ///< the cells whose lower corner lies in the block (m)
    float max_height = 0.f;        ///< max of block_max: the whole tile's bilinear surface (m)
    std::atomic<std::uint64_t> last_epoch{0};
  };

  Terrain(MaterialPtr material, TerrainOptions options = {});

  const Material& material() const { return *material_; }
  const TerrainOptions& options() const { return options_; }
  double finestTexel() const { return texel0_; }
  double minHeight() const { return min_h_; }
  double maxHeight() const { return max_h_; }
  /// True when the relief is at most options().flat_relief_m: rendered as a plane.
  bool isFlat() const { return flat_; }
  /// Height of that plane: the nominal ground level 0 clamped into [minHeight, maxHeight].
  double flatHeight() const { return flat_h_; }
  /// Whether rays from height oz cross the relief at one level each (Sampler::firstHits): oz
  /// lies at least the relief's depth above its top (oz - maxHeight >= maxHeight -
  /// minHeight), so the footprint t * angle grows at most twofold, by r = (oz - minHeight) /
  /// (oz - maxHeight), from where a descending ray enters the relief's range to where it
  /// leaves it, whatever its direction. Seed 000's and seed 001's rigs, at 0.9 m and 0.453 m
  /// over relief of at most about 0.1 m, are such cameras; a point on the ground is not.
  bool oneLevelPerRay(double oz) const { return oz - max_h_ >= max_h_ - min_h_; }
  /// The height where such a ray's footprint sets its level: the relief's middle.
  double levelHeight() const { return 0.5 * (min_h_ + max_h_); }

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
    /// The mip level pair and blend weight albedo() uses for a footprint: samples with
    /// (nearly) the same footprint, such as the sub-samples of one pixel, can share it.
    struct Lod {
      int level = 0;      ///< the finer of the two levels blended
      float blend = 0.f;  ///< weight of level + 1, in [0, 1)
      bool two = false;   ///< whether level + 1 is blended in at all
    };
    Lod lodFor(double footprint_m) const;
    /// lodFor's constants, for doing its operations in vector lanes (ground_row_packets.cpp):
    /// 1 / the finest texel, the coarsest level (levels - 1) and the number of levels.
    double lodInvTexel() const { return inv_texel_[0]; }
    double lodMaxLevel() const { return max_level_; }
    int lodLevels() const { return terrain_.options_.levels; }
    /// albedo() with the level pair given.
    float albedo(double x, double y, const Lod& lod);
    /// albedo(x[k], y[k], lod) for k < count, into out[k]: the points of one pixel, which
    /// nearly always lie in one tile, fetched once for all of them (and kept for the next
    /// call at the same level: the next pixel's points mostly lie in it too).
    void albedos(const double* x, const double* y, int count, const Lod& lod, float* out);
    /// albedo(x[k], y[k], lods[k]) for k < count, into out[k]: the same values to the bit.
    /// Where the CPU can (packetMarchAvailable), four consecutive points, each at its own level,
    /// are looked up together where each lies in the tile last looked up at its level (kept
    /// from call to call), in the lanes of vector operations that do albedos()'s operations in
    /// its order (terrain_lookup_packets.cpp); the others, and all with setPacketMarch(false),
    /// one by one (their tiles then kept for their levels).
    void albedosEach(const double* x, const double* y, const Lod* lods, int count, float* out);
    /// Height (m) by bilinear interpolation at a level (0 = finest).
    float height(double x, double y, int level = 0);
    /// The bilinear cell of a level holding (x, y): its corner heights (v10 is the corner
    /// one texel along x, v01 along y) and where (x, y) lies in it (u, w in [0, 1)).
    struct Cell {
      double u = 0.0, w = 0.0;
      float v00 = 0.f, v10 = 0.f, v01 = 0.f, v11 = 0.f;
    };
    void heightCell(int level, double x, double y, Cell* cell);
    /// Level whose texel best matches a footprint (fractional).
    double levelFor(double footprint_m) const;
    /// Where a ray met the surface: its parameter and the surface's height gradient there
    /// (of the cell hit, so the normal belongs to the surface the ray met).
    struct SurfaceHit {
      double t = -1.0;                ///< ray parameter (m); < 0: no crossing
      double dzdx = 0.0, dzdy = 0.0;  ///< height gradient (m/m)
    };
    /// First crossing of the ray o + t d (d.z < 0) with the height field for t in [t0, t1)
    /// (a range the march narrows itself to where the ray is between minHeight and maxHeight).
    /// The ray is walked through the tiles and, block to block (a 2D DDA), through the blocks
    /// of kBlock x kBlock cells of the level matching its footprint t * pixel_angle: from
    /// o, where Terrain::oneLevelPerRay(o.z()), the footprint where the ray crosses the
    /// relief's middle height (t = (levelHeight() - o.z) / d.z, whatever t0), all along the
    /// ray; otherwise the footprint at each block's entry, the level going coarser along the
    /// ray. The level's texel is then between half the footprint and the footprint where it
    /// is chosen, and within the relief between (1 + r) / 4r and (1 + r) / 2 of the footprint
    /// (r: oneLevelPerRay's ratio, at most 2; 1.11 for seed 000's rig over sugar beet). A tile
    /// or block whose maximum the ray passes above is skipped whole.
    /// Inside a block every bilinear cell the ray crosses is looked at, and the crossing with
    /// its surface, a quadratic in t, is solved exactly. A flat terrain is its plane.
    SurfaceHit firstHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t0, double t1,
                        double pixel_angle);
    /// firstHit for count rays from o (ray k: direction dirs[k], range [t0s[k], t1s[k]),
    /// pixel_angles[k]), their marches interleaved so that their memory and arithmetic
    /// latencies overlap: the same hits as count calls of firstHit.
    /// Where the CPU can (packetMarchAvailable), consecutive rays (the sub-samples of one
    /// pixel) are marched four at a time, in the lanes of vector operations, where they start
    /// at one level in one tile: each lane does the one-by-one march's operations on the same
    /// values, so the hits are the same. Where the CPU has AVX-512 (eightLanesAvailable,
    /// setPacketLanes), eight at a time instead. A ray leaves its packet where it would enter
    /// another tile or take a coarser level, where it starts at another level or in another
    /// tile than the packet's first ray, and as one of the last count % 4 (or 8) rays; the rays
    /// left are packed again (eight at a time while there are eight, then four) and marched on
    /// from there (three times at most), and those still left are marched one by one.
    /// The rays are taken kHitsChunk at a time: those a packet leaves are packed again only
    /// among the rays of their chunk, so a caller that passes this many at once (the
    /// renderer's groups) gives them the most company.
    static constexpr int kHitsChunk = 256;
    void firstHits(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count, const double* t0s,
                   const double* t1s, const double* pixel_angles, SurfaceHit* hits);
    /// Whether firstHits marches rays four at a time and albedosEach looks its points up together
    /// (default true); false: one by one (for comparison).
    void setPacketMarch(bool on) { packets_ = on; }
    /// The widest lanes of that march: 8 (default; eight rays at a time where the CPU has
    /// AVX-512, eightLanesAvailable, otherwise four) or 4 (four at a time only). The hits are
    /// the same either way.
    void setPacketLanes(int lanes) { lanes_ = lanes == 4 ? 4 : 8; }
    int packetLanes() const { return lanes_; }
    /// Whether this CPU runs the four-lane march: on x86-64 with AVX2 (elsewhere every ray is
    /// marched one by one, whatever setPacketMarch says).
    static bool packetMarchAvailable();
    /// Whether the CPU has AVX-512 (F, DQ and VL), for the eight-lane march (x86-64 only).
    static bool eightLanesAvailable();
    /// Rays the four-lane march has finished (met the surface or left its range) since this
    /// sampler was made, without handing them to the one-by-one march (for tests).
    std::uint64_t packetRays() const { return packet_rays_; }

   private:
    /// firstHits one ray at a time (their steps interleaved).
    void marchEach(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count, const double* t0s,
                   const double* t1s, const double* pixel_angles, SurfaceHit* hits);
    /// The four-lane march of rays 4k .. 4k + 3 (terrain_packets.cpp): fills hits[] for the
    /// rays it finishes; the others' indices go to left[], with where the one-by-one march
    /// takes each up (left_t0[]); returns how many those are (count % 4 of them the last).
    int marchPackets(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count, const double* t0s,
                     const double* t1s, const double* pixel_angles, SurfaceHit* hits, int* left,
                     double* left_t0);
    /// The same march in eight lanes, rays 8k .. 8k + 7 (terrain_packets8.cpp; AVX-512, where
    /// eightLanesAvailable): the same hits, rays left and left_t0 for each ray as marchPackets.
    int marchPackets8(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count, const double* t0s,
                      const double* t1s, const double* pixel_angles, SurfaceHit* hits, int* left,
                      double* left_t0);
    /// Both, written once for L lanes (terrain_packets_lanes.h).
    template <int L>
    int marchLanes(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count, const double* t0s,
                   const double* t1s, const double* pixel_angles, SurfaceHit* hits, int* left,
                   double* left_t0);
    struct Slot {
      int level = -1;
      std::int64_t ix = 0, iy = 0;
      std::shared_ptr<const Tile> tile;
    };
    const Tile& fetch(int level, std::int64_t ix, std::int64_t iy);
    /// albedosEach's lookups in vector lanes (AVX2), four points at a time from the first, up
    /// to the first four of which one does not lie in its level's current tile
    /// (level_tiles_): returns how many points it did (a multiple of four).
    int albedosLanes(const double* x, const double* y, const Lod* lods, int count, float* out);
    /// albedos(), starting from the tile of the last call with kCarry (and keeping its own for
    /// the next) or from none.
    template <bool kCarry>
    void lookUp(const double* x, const double* y, int count, const Lod& lod, float* out);
    const Tile& fetchSlow(int level, std::int64_t ix, std::int64_t iy);
    /// Bilinear height at a level.
    float bilinearHeight(int level, double x, double y);

    const Terrain& terrain_;
    std::vector<Slot> slots_;
    int shift_ = 7;                  ///< log2(tile_texels)
    // The last tile used at each level: consecutive samples nearly always hit it.
    struct Last {
      std::int64_t ix = 0, iy = 0;
      const Tile* tile = nullptr;
    };
    std::vector<Last> last_;
    // albedos()'s current tile, kept from call to call: its level, first texel and albedo
    // pairs (valid while the tile is cached: tiles are evicted only between frames).
    struct Cursor {
      int level = -1;
      std::int64_t origin_x = 0, origin_y = 0;
      const float* data = nullptr;
    };
    Cursor cursor_;
    // Per level, the tile albedosEach looked up last at that level (data == nullptr: none yet):
    // its first texel's coordinates shifted by 2^31, as splitTexel counts them (exact in
    // doubles), and its albedo pairs.
    struct LevelTile {
      double first_x = 0.0, first_y = 0.0;
      const float* data = nullptr;
    };
    std::vector<LevelTile> level_tiles_;
    std::vector<double> inv_texel_;  ///< 1 / texel size of each level
    std::vector<double> texel_;      ///< texel size of each level (m)
    double max_level_ = 0.0;         ///< levels - 1
    bool packets_ = true;            ///< see setPacketMarch
    int lanes_ = 8;                  ///< see setPacketLanes
    std::uint64_t packet_rays_ = 0;  ///< see packetRays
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
  double min_h_ = 0.0, max_h_ = 0.0, flat_h_ = 0.0;  // cached from the material
  bool flat_ = true;
  mutable std::mutex mutex_;
  mutable std::unordered_map<Key, std::shared_ptr<Tile>, KeyHash> tiles_;
  std::atomic<std::uint64_t> epoch_{1};
};

// ---- hot path, inline ------------------------------------------------------------------

/// floor(g) for a texel coordinate, and the fraction g - floor(g): g is shifted by 2^31 so that
/// truncation is the floor (one conversion each way instead of a compare and correction);
/// exact to 2^-21 texel for |g| < 2^31 texels (thousands of km at millimetre texels).
inline std::int64_t splitTexel(double g, double* frac) {
  constexpr double kOffset = 2147483648.0;  // 2^31
  const double s = g + kOffset;
  const auto i = static_cast<std::int64_t>(s);
  *frac = s - static_cast<double>(i);
  return i - (std::int64_t{1} << 31);
}

/// floor(g) by the same shift as splitTexel (and so the same cell).
inline std::int64_t floorTexel(double g) {
  constexpr double kOffset = 2147483648.0;  // 2^31
  return static_cast<std::int64_t>(g + kOffset) - (std::int64_t{1} << 31);
}

inline const Terrain::Tile& Terrain::Sampler::fetch(int level, std::int64_t ix, std::int64_t iy) {
  const Last& l = last_[static_cast<std::size_t>(level)];
  if (l.tile && l.ix == ix && l.iy == iy) return *l.tile;
  return fetchSlow(level, ix, iy);
}

inline double Terrain::Sampler::levelFor(double footprint_m) const {
  // log2(footprint / texel0) with a piecewise-linear log2 (exact at powers of two, within
  // 0.09 of a level between them): the level only sets the blend between mip levels, and a
  // monotonic, continuous approximation keeps the filtering smooth at a tenth of the cost.
  // With r = m * 2^e, m in [1, 2): log2 r ~ e + (m - 1), read off the IEEE-754 bits (the
  // same value as frexp would give, without the libm call). r > 1 is finite or +inf.
  const double r = footprint_m * inv_texel_[0];
  if (!(r > 1.0)) return 0.0;
  std::uint64_t bits;
  std::memcpy(&bits, &r, sizeof bits);
  const int e = static_cast<int>(bits >> 52) - 1023;  // sign bit is 0
  const std::uint64_t mant_bits = (bits & 0x000FFFFFFFFFFFFFull) | 0x3FF0000000000000ull;
  double m;
  std::memcpy(&m, &mant_bits, sizeof m);
  const double l = e + (m - 1.0);
  return std::min(l, max_level_);
}

/// The pairs (albedo, coarser albedo) of a tile's texels as 2-vectors: one bilinear
/// interpolation gives both levels of a trilinear lookup (GCC's generic vectors: SSE on
/// x86-64, NEON on arm64).
typedef float AlbedoPair __attribute__((vector_size(8)));

/// Bilinear interpolation of the pairs at c0 (texel i, j), c0 + stride (i + 1, j), c0 + 2 (i, j + 1)
/// and c0 + stride + 2, at fractions (ax, ay): the same operations, in the same order, as
/// interpolating each level by itself. The pairs of (i, j) and (i, j + 1) lie side by side, so
/// one 4-vector holds both, and one interpolation along x serves the two rows (j and j + 1).
inline AlbedoPair bilinearPair(const float* c0, std::size_t stride, float ax, float ay) {
  typedef float Float4 __attribute__((vector_size(16)));
  Float4 row0, row1;  // {(i, j), (i, j + 1)} and {(i + 1, j), (i + 1, j + 1)}
  std::memcpy(&row0, c0, sizeof row0);
  std::memcpy(&row1, c0 + stride, sizeof row1);
  const Float4 along_x = row0 + ax * (row1 - row0);  // {top, bottom}
  const AlbedoPair top = {along_x[0], along_x[1]}, bot = {along_x[2], along_x[3]};
  return top + ay * (bot - top);
}

inline float Terrain::Sampler::bilinearHeight(int level, double x, double y) {
  Cell c;
  heightCell(level, x, y, &c);
  const float ax = static_cast<float>(c.u), ay = static_cast<float>(c.w);
  const float top = c.v00 + ax * (c.v10 - c.v00);
  const float bot = c.v01 + ax * (c.v11 - c.v01);
  return top + ay * (bot - top);
}

inline void Terrain::Sampler::heightCell(int level, double x, double y, Cell* cell) {
  const double inv = inv_texel_[static_cast<std::size_t>(level)];
  const std::int64_t gi = splitTexel(x * inv - 0.5, &cell->u), gj = splitTexel(y * inv - 0.5, &cell->w);
  if (terrain_.flat_) {
    cell->v00 = cell->v10 = cell->v01 = cell->v11 = static_cast<float>(terrain_.flat_h_);
    return;
  }
  const int n = terrain_.options_.tile_texels;
  const int stride = n + 1;
  const std::int64_t mask = n - 1;
  const Tile& t = fetch(level, gi >> shift_, gj >> shift_);
  const float* c0 = t.height.data() + static_cast<std::size_t>(gi & mask) * stride + static_cast<std::size_t>(gj & mask);
  cell->v00 = c0[0];
  cell->v10 = c0[stride];
  cell->v01 = c0[1];
  cell->v11 = c0[stride + 1];
}

inline float Terrain::Sampler::height(double x, double y, int level) {
  if (terrain_.flat_) return static_cast<float>(terrain_.flat_h_);
  return bilinearHeight(level, x, y);
}

inline Terrain::Sampler::Lod Terrain::Sampler::lodFor(double footprint_m) const {
  const double l = levelFor(footprint_m);
  Lod lod;
  lod.level = static_cast<int>(l);
  lod.blend = static_cast<float>(l - lod.level);
  lod.two = !(lod.blend < 1e-3f || lod.level + 1 >= terrain_.options_.levels);
  return lod;
}

inline float Terrain::Sampler::albedo(double x, double y, const Lod& lod) {
  float v;
  lookUp<false>(&x, &y, 1, lod, &v);
  return v;
}

inline void Terrain::Sampler::albedos(const double* x, const double* y, int count, const Lod& lod, float* out) {
  lookUp<true>(x, y, count, lod, out);
}

template <bool kCarry>
inline void Terrain::Sampler::lookUp(const double* x, const double* y, int count, const Lod& lod, float* out) {
  // The level's constants and the current tile in locals: a tile fetched on the way changes
  // none of them.
  const int level = lod.level;
  const int n = terrain_.options_.tile_texels;
  const std::size_t stride = 2 * static_cast<std::size_t>(n + 1);  // pairs
  const double inv = inv_texel_[static_cast<std::size_t>(level)];
  const std::int64_t mask = n - 1;
  const int shift = shift_;
  // A weight of 0 for level + 1 where it is not blended in: v0 + 0 (v1 - v0) is v0 exactly.
  const float blend = lod.two ? lod.blend : 0.f;
  // The current tile by its first texel (origin_x, origin_y): a point is in it when its texel
  // differs from that in no bit above the tile's. With kCarry, it is carried from call to call
  // at the same level (neighbouring pixels mostly share their tile). No tile yet: an origin
  // that no texel (|g| < 2^32) shares those bits with.
  const bool same_level = kCarry && level == cursor_.level;
  std::int64_t origin_x = same_level ? cursor_.origin_x : std::int64_t{1} << 62;
  std::int64_t origin_y = same_level ? cursor_.origin_y : 0;
  const float* data = kCarry ? cursor_.data : nullptr;
  const auto tile_texels = static_cast<std::uint64_t>(n);
  for (int k = 0; k < count; ++k) {
    double fx, fy;
    const std::int64_t gi = splitTexel(x[k] * inv - 0.5, &fx), gj = splitTexel(y[k] * inv - 0.5, &fy);
    // (Without kCarry, the first point fetches its tile whatever the test.)
    if ((!kCarry && k == 0) || static_cast<std::uint64_t>((gi ^ origin_x) | (gj ^ origin_y)) >= tile_texels) {
      origin_x = gi & ~mask;
      origin_y = gj & ~mask;
      data = fetch(level, gi >> shift, gj >> shift).albedo.data();
    }
    const float a = static_cast<float>(fx), b = static_cast<float>(fy);
    const float* c0 = data + static_cast<std::size_t>(gi & mask) * stride + 2 * static_cast<std::size_t>(gj & mask);
    const AlbedoPair v = bilinearPair(c0, stride, a, b);
    out[k] = v[0] + blend * (v[1] - v[0]);
  }
  if constexpr (kCarry) cursor_ = {level, origin_x, origin_y, data};
}

inline float Terrain::Sampler::albedo(double x, double y, double footprint_m) {
  return albedo(x, y, lodFor(footprint_m));
}

}  // namespace agrivo::sim
