#include "agrivo/sim/terrain.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"
#include "agrivo/sim/bilinear_root.h"

namespace agrivo::sim {

bool TerrainOptions::Check(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (tile_texels < 8 || tile_texels > 4096 || (tile_texels & (tile_texels - 1)) != 0)
    return fail("tile_texels must be a power of two in [8, 4096]");
  if (!(finest_texel_m >= 0.0) || !std::isfinite(finest_texel_m)) return fail("finest_texel_m must be >= 0");
  if (levels < 1 || levels > 24) return fail("levels must be in [1, 24]");
  if (max_tiles < 16) return fail("max_tiles must be >= 16");
  if (!(flat_relief_m >= 0.0)) return fail("flat_relief_m must be >= 0");
  return true;
}

std::size_t Terrain::KeyHash::operator()(const Key& k) const {
  std::uint64_t h = static_cast<std::uint64_t>(k.ix) * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<std::uint64_t>(k.iy) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
  h ^= static_cast<std::uint64_t>(k.level) * 0x165667B19E3779F9ull;
  return static_cast<std::size_t>(h ^ (h >> 29));
}

Terrain::Terrain(MaterialPtr material, TerrainOptions options)
    : material_(std::move(material)), options_(options) {
  AGRIVO_CHECK(material_ != nullptr, "Terrain needs a material");
  std::string why;
  if (!options_.Check(&why)) throw InvalidArgument("TerrainOptions: " + why);
  texel0_ = options_.finest_texel_m > 0.0 ? options_.finest_texel_m : material_->finestTexel();
  if (!(texel0_ > 0.0)) throw InvalidArgument("material '" + material_->name() + "' has no valid texel size");
  min_h_ = material_->minHeight();
  max_h_ = material_->maxHeight();
  if (!(min_h_ <= max_h_) || !std::isfinite(min_h_) || !std::isfinite(max_h_))
    throw InvalidArgument("material '" + material_->name() + "' has invalid height bounds");
  flat_ = max_h_ - min_h_ <= options_.flat_relief_m;
  flat_h_ = std::clamp(0.0, min_h_, max_h_);
}

void Terrain::beginEpoch() {
  const std::uint64_t now = epoch_.fetch_add(1) + 1;
  std::lock_guard<std::mutex> lock(mutex_);
  if (tiles_.size() <= options_.max_tiles) return;
  const auto keep = static_cast<std::uint64_t>(options_.keep_epochs);
  for (auto it = tiles_.begin(); it != tiles_.end();) {
    if (it->second->last_epoch.load() + keep < now)
      it = tiles_.erase(it);
    else
      ++it;
  }
}

std::size_t Terrain::cachedTiles() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tiles_.size();
}

std::shared_ptr<const Terrain::Tile> Terrain::tile(int level, std::int64_t ix, std::int64_t iy) const {
  const Key key{level, ix, iy};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = tiles_.find(key);
    if (it != tiles_.end()) {
      it->second->last_epoch.store(epoch_.load());
      return it->second;
    }
  }
  // Generate outside the lock (another thread may generate the same tile: same values).
  const int n = options_.tile_texels;
  const int m = n + 1;  // own texels plus the neighbours' first row and column
  auto t = std::make_shared<Tile>();
  t->albedo.resize(2 * static_cast<std::size_t>(m) * m);
  // A flat terrain is rendered as a plane: its heights are never read.
  if (!flat_) t->height.resize(static_cast<std::size_t>(m) * m);
  const double texel = texel0_ * std::ldexp(1.0, level);
  // The material fills the tile with a margin of 2 texels below and 1 above in x and y (local
  // texels -2 .. n + 1), which the coarser level's values below need.
  constexpr int kLo = 2;
  const int mf = n + 4;
  TileRequest req;
  req.x0 = static_cast<double>(ix * n - kLo) * texel;
  req.y0 = static_cast<double>(iy * n - kLo) * texel;
  req.texel_m = texel;
  req.n = mf;
  req.need_height = !flat_;
  std::vector<float> a_rows(static_cast<std::size_t>(mf) * mf), h_rows(a_rows.size());
  material_->fillTile(req, a_rows.data(), h_rows.data());
  // Row by row from the material (index (j + kLo) * mf + i + kLo); the tile keeps columns
  // (i * m + j).
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < m; ++i) {
      const std::size_t src = static_cast<std::size_t>(j + kLo) * mf + (i + kLo);
      const std::size_t dst = static_cast<std::size_t>(i) * m + j;
      t->albedo[2 * dst] = a_rows[src];
      if (!flat_) t->height[dst] = h_rows[src];
    }
  // The next coarser level at this level's texel centres, for trilinear filtering with one
  // lookup (see Tile). A coarser texel is the box average of the 2x2 texels it covers (the
  // box filter every material's levels follow). Fine texel i (centre (ix n + i + 0.5) texel)
  // lies at coarse texel coordinate (ix n + i) / 2 - 0.25: coarse texels c = 0 .. n / 2 + 1
  // from ix n / 2 - 1 cover the tile, with bilinear weights 0.75 / 0.25 alternating; coarse
  // texel c averages fine texels 2c - 2 and 2c - 1.
  if (level + 1 < options_.levels) {
    const int nc = n / 2 + 2;
    std::vector<float> c_rows(static_cast<std::size_t>(nc) * nc);
    for (int cj = 0; cj < nc; ++cj)
      for (int ci = 0; ci < nc; ++ci) {
        const float* f0 = a_rows.data() + static_cast<std::size_t>(2 * cj) * mf + 2 * ci;  // fine 2c - 2
        const float* f1 = f0 + mf;
        c_rows[static_cast<std::size_t>(cj) * nc + ci] = 0.25f * ((f0[0] + f0[1]) + (f1[0] + f1[1]));
      }
    for (int i = 0; i < m; ++i) {
      const int ci = i / 2 + (i % 2);
      const float wi = i % 2 == 0 ? 0.75f : 0.25f;
      for (int j = 0; j < m; ++j) {
        const int cj = j / 2 + (j % 2);
        const float wj = j % 2 == 0 ? 0.75f : 0.25f;
        const float* r0 = c_rows.data() + static_cast<std::size_t>(cj) * nc + ci;
        const float* r1 = r0 + nc;
        const float top = r0[0] + wi * (r0[1] - r0[0]);
        const float bot = r1[0] + wi * (r1[1] - r1[0]);
        t->albedo[2 * (static_cast<std::size_t>(i) * m + j) + 1] = top + wj * (bot - top);
      }
    }
  } else {
    for (std::size_t k = 0; k < static_cast<std::size_t>(m) * m; ++k) t->albedo[2 * k + 1] = t->albedo[2 * k];
  }
  // Block maxima: a block's cells have lower corners k in [b*B, b*B + B) and read texels up
  // to b*B + B, so the maximum runs over B + 1 texels in each direction.
  const int nb = n / kBlock;
  t->block_max.assign(static_cast<std::size_t>(nb) * nb, 0.f);
  for (int bj = 0; bj < nb; ++bj)
    for (int bi = 0; bi < nb; ++bi) {
      float mx = -1e30f;
      if (flat_) mx = static_cast<float>(flat_h_);
      for (int j = bj * kBlock; !flat_ && j <= bj * kBlock + kBlock; ++j)
        for (int i = bi * kBlock; i <= bi * kBlock + kBlock; ++i)
          mx = std::max(mx, t->height[static_cast<std::size_t>(i) * m + j]);
      t->block_max[static_cast<std::size_t>(bj) * nb + bi] = mx;
    }
  t->max_height = *std::max_element(t->block_max.begin(), t->block_max.end());
  t->last_epoch.store(epoch_.load());
  std::lock_guard<std::mutex> lock(mutex_);
  const auto [it, inserted] = tiles_.emplace(key, t);
  return it->second;
}

// ---------------------------------------------------------------------------------------

Terrain::Sampler::Sampler(const Terrain& terrain) : terrain_(terrain), slots_(4096) {
  shift_ = 0;
  while ((1 << shift_) < terrain.options_.tile_texels) ++shift_;
  for (int l = 0; l < terrain.options_.levels; ++l) {
    inv_texel_.push_back(1.0 / (terrain.texel0_ * std::ldexp(1.0, l)));
    texel_.push_back(1.0 / inv_texel_.back());  // as the block bounds used before
  }
  max_level_ = static_cast<double>(terrain.options_.levels - 1);
  last_.resize(static_cast<std::size_t>(terrain.options_.levels));
  level_tiles_.resize(static_cast<std::size_t>(terrain.options_.levels));
}

const Terrain::Tile& Terrain::Sampler::fetchSlow(int level, std::int64_t ix, std::int64_t iy) {
  const std::size_t h = (static_cast<std::size_t>(ix) * 73856093u ^ static_cast<std::size_t>(iy) * 19349663u ^
                         static_cast<std::size_t>(level) * 83492791u) & (slots_.size() - 1);
  Slot& s = slots_[h];
  if (!s.tile || s.level != level || s.ix != ix || s.iy != iy) {
    s.tile = terrain_.tile(level, ix, iy);
    s.level = level;
    s.ix = ix;
    s.iy = iy;
  }
  last_[static_cast<std::size_t>(level)] = {ix, iy, s.tile.get()};
  return *s.tile;
}

namespace {

// One ray's march in Terrain::Sampler::firstHits: walking blocks (kWalk) or crossing the
// cells of one block (kCell).
struct MarchState {
  enum Mode : int { kWalk, kCell, kDone };
  int mode;
  int level;  // level of the grid below (-1: none yet)
  int guard;
  double dx, dy, inv_dx, inv_dy;  // direction (x, y) and 1 / each (0 if ~0); d.z is in dz
  double dz, inv_dz, t, t1, pixel_angle;
  double t_level;     // where the footprint sets the level (< 0: at each block's entry)
  double t_level_up;  // from here on the footprint may ask for a coarser level
  // The ray in grid coordinates of `level`: g(t) = g0 + t * dg, cell (i, j) = [i, i+1) x [j, j+1).
  double gx0, gy0, du, dw, inv_du, inv_dw, nudge;
  // inf_x: +inf where the ray is parallel to the x axis (it never crosses a boundary along
  // x), else 0, added to each crossing time; up_x: 1 where the ray goes towards +x (it leaves
  // a cell through its upper boundary), else 0. The same along y.
  double inf_x, inf_y;
  int up_x, up_y;
  // The tile walked over: its first cell (ti0, tj0); the block the ray is in (bx, by within
  // the tile), where the ray crosses the next block boundary along x and y (tbx, tby) and the
  // step of those per block (dtbx, dtby).
  const Terrain::Tile* tile;
  std::int64_t ti0, tj0;
  double px0, py0;  // gx0 - ti0, gy0 - tj0: the ray's grid coordinates from the tile's first cell
  int bx, by, si, sj;
  double tbx, tby, dtbx, dtby;
  // The cells of the block being crossed: the current cell (ci, cj) in the tile, where the
  // ray leaves the block, the next cell boundaries along x and y, their steps, and where the
  // ray entered the current cell.
  int ci, cj;
  const float* h;
  double t_leave, tx, ty, step_x, step_y, ta;
};

}  // namespace

Terrain::Sampler::SurfaceHit Terrain::Sampler::firstHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                                        double t0, double t1, double pixel_angle) {
  SurfaceHit hit;
  firstHits(o, &d, 1, &t0, &t1, &pixel_angle, &hit);
  return hit;
}

void Terrain::Sampler::firstHits(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count,
                                 const double* t0s, const double* t1s, const double* pixel_angles,
                                 SurfaceHit* hits) {
  if (!packets_ || terrain_.flat_ || count < 4 || !packetMarchAvailable()) {
    marchEach(o, dirs, count, t0s, t1s, pixel_angles, hits);
    return;
  }
  // In chunks. The rays the packets leave (at a tile's edge, a level change, ...) are gathered
  // and marched in packets again from where each was left, up to kRepacks times: they mostly
  // leave together (a pixel's four rays cross the same edge), and the lane march of a ray from
  // t0 on is the one-by-one march's from there, so the hits are the same. The rays still left
  // then go to the one-by-one march. With eight lanes (AVX-512), each pass of eight rays or more
  // goes eight at a time (in the first, four pixels' sub-samples of one sub-sample row), a
  // shorter one four at a time.
  constexpr int kChunk = kHitsChunk, kRepacks = 3;
  const bool eight = lanes_ == 8 && eightLanesAvailable();
  // The lane march for n rays: eight lanes where the CPU has them and there are eight rays.
  const auto march = [&](const Eigen::Vector3d* d, int n, const double* t0, const double* t1, const double* pa,
                         SurfaceHit* h, int* out, double* out_t0) {
    return eight && n >= 8 ? marchPackets8(o, d, n, t0, t1, pa, h, out, out_t0)
                           : marchPackets(o, d, n, t0, t1, pa, h, out, out_t0);
  };
  int left[kChunk], again[kChunk], index[2][kChunk];
  double left_t0[kChunk], again_t0[kChunk], left_t1[2][kChunk], left_angle[2][kChunk];
  Eigen::Vector3d left_dirs[2][kChunk];
  SurfaceHit left_hits[kChunk];
  for (int base = 0; base < count; base += kChunk) {
    const int m = std::min(kChunk, count - base);
    int n_left = march(dirs + base, m, t0s + base, t1s + base, pixel_angles + base, hits + base, left, left_t0);
    if (n_left == 0) continue;
    int cur = 0;  // which of the two buffers holds the rays left
    for (int i = 0; i < n_left; ++i) {
      const int k = base + left[i];
      index[0][i] = k;
      left_dirs[0][i] = dirs[k];
      left_t1[0][i] = t1s[k];
      left_angle[0][i] = pixel_angles[k];
    }
    for (int pass = 0; pass < kRepacks && n_left >= 4; ++pass) {
      const int n_again =
          march(left_dirs[cur], n_left, left_t0, left_t1[cur], left_angle[cur], left_hits, again, again_t0);
      // The rays finished (not in again[]) keep their hits; the others move to the other buffer.
      bool still[kChunk] = {};
      for (int j = 0; j < n_again; ++j) still[again[j]] = true;
      for (int i = 0; i < n_left; ++i)
        if (!still[i]) hits[index[cur][i]] = left_hits[i];
      const int next = 1 - cur;
      for (int j = 0; j < n_again; ++j) {
        const int i = again[j];
        index[next][j] = index[cur][i];
        left_dirs[next][j] = left_dirs[cur][i];
        left_t1[next][j] = left_t1[cur][i];
        left_angle[next][j] = left_angle[cur][i];
        left_t0[j] = again_t0[j];
      }
      cur = next;
      n_left = n_again;
    }
    if (n_left == 0) continue;
    marchEach(o, left_dirs[cur], n_left, left_t0, left_t1[cur], left_angle[cur], left_hits);
    for (int i = 0; i < n_left; ++i) hits[index[cur][i]] = left_hits[i];
  }
}

void Terrain::Sampler::marchEach(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count,
                                 const double* t0s, const double* t1s, const double* pixel_angles,
                                 SurfaceHit* hits) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double oz = o.z();
  const double max_h = terrain_.max_h_, min_h = terrain_.min_h_;
  // One level per ray, the footprint's where the ray crosses levelHeight (oneLevelPerRay).
  const bool one_level = terrain_.oneLevelPerRay(oz);
  const double level_h = terrain_.levelHeight();
  const int n = terrain_.options_.tile_texels;
  const int stride = n + 1;
  const int nb = n / kBlock;
  const std::int64_t mask = n - 1;
  // Where the ray leaves [lo, lo + width) along one axis (+inf if parallel to it).
  auto leaveAt = [](double g0, double inv_dg, std::int64_t lo, int width) {
    if (inv_dg > 0.0) return (static_cast<double>(lo + width) - g0) * inv_dg;
    if (inv_dg < 0.0) return (static_cast<double>(lo) - g0) * inv_dg;
    return kInf;
  };

  constexpr int kPacket = 64;
  MarchState st[kPacket];
  int active[kPacket];
  for (int base = 0; base < count; base += kPacket) {
    const int m = std::min(kPacket, count - base);
    int n_active = 0;
    for (int r = 0; r < m; ++r) {
      const Eigen::Vector3d& d = dirs[base + r];
      SurfaceHit& hit = hits[base + r];
      hit = SurfaceHit();
      const double t0 = t0s[base + r], t1 = t1s[base + r];
      if (!(d.z() < 0.0)) continue;
      if (terrain_.flat_) {
        const double t = (terrain_.flat_h_ - oz) / d.z();
        if (t >= t0 && t < t1) hit.t = t;
        continue;
      }
      MarchState& s = st[r];
      s.mode = MarchState::kWalk;
      s.level = -1;
      s.guard = 0;
      s.dx = d.x();
      s.dy = d.y();
      s.inv_dx = std::fabs(d.x()) > 1e-300 ? 1.0 / d.x() : 0.0;
      s.inv_dy = std::fabs(d.y()) > 1e-300 ? 1.0 / d.y() : 0.0;
      s.si = d.x() > 0.0 ? 1 : -1;
      s.sj = d.y() > 0.0 ? 1 : -1;
      s.up_x = d.x() > 0.0 ? 1 : 0;
      s.up_y = d.y() > 0.0 ? 1 : 0;
      s.inf_x = s.inv_dx != 0.0 ? 0.0 : kInf;
      s.inf_y = s.inv_dy != 0.0 ? 0.0 : kInf;
      s.dz = d.z();
      s.inv_dz = 1.0 / d.z();
      // Only between the heights of the terrain's highest and lowest points can it be met.
      s.t = std::max(t0, (max_h - oz) * s.inv_dz);
      s.t_level = one_level ? (level_h - oz) * s.inv_dz : -1.0;
      s.t1 = std::min(t1, (min_h - oz) * s.inv_dz);
      s.pixel_angle = pixel_angles[base + r];
      active[n_active++] = r;
    }

    // Places the ray at s.t: its level (the footprint's there), its tile (tiles it passes above
    // are skipped whole, and the ray is brought down to its tile's maximum) and its block.
    // False when the march ends.
    auto locate = [&](MarchState& s) {
      for (; s.t < s.t1 && s.guard < (1 << 22); ++s.guard) {
        double t = s.t;
        // (>= 0: the truncation is the floor.)
        const int l = static_cast<int>(levelFor((s.t_level < 0.0 ? t : s.t_level) * s.pixel_angle));
        if (l != s.level) {
          s.level = l;
          const double inv = inv_texel_[static_cast<std::size_t>(l)];
          const double texel = texel_[static_cast<std::size_t>(l)];
          s.gx0 = o.x() * inv - 0.5;
          s.gy0 = o.y() * inv - 0.5;
          s.du = s.dx * inv;
          s.dw = s.dy * inv;
          s.inv_du = s.inv_dx * texel;  // 0 where the ray is parallel to the axis
          s.inv_dw = s.inv_dy * texel;
          s.step_x = s.inv_du != 0.0 ? std::fabs(s.inv_du) : kInf;
          s.step_y = s.inv_dw != 0.0 ? std::fabs(s.inv_dw) : kInf;
          s.dtbx = kBlock * s.step_x;
          s.dtby = kBlock * s.step_y;
          // A step of 1e-4 cell past a boundary along the faster axis, so that the next
          // lookup lands beyond it.
          s.nudge = 1e-4 * std::min(s.step_x, s.step_y);
          // levelFor is exact at powers of two: the next level starts at a footprint of its
          // texel (looked at again from there).
          s.t_level_up = s.t_level < 0.0 && l + 1 < terrain_.options_.levels && s.pixel_angle > 0.0
                             ? texel_[static_cast<std::size_t>(l + 1)] / s.pixel_angle
                             : kInf;
        }
        std::int64_t gi = floorTexel(s.gx0 + t * s.du), gj = floorTexel(s.gy0 + t * s.dw);
        const Tile& tile = fetch(s.level, gi >> shift_, gj >> shift_);
        const std::int64_t ti0 = gi & ~mask, tj0 = gj & ~mask;  // the tile's first cell
        const double z = oz + t * s.dz;
        if (z > static_cast<double>(tile.max_height)) {
          const double t_tile = std::min(leaveAt(s.gx0, s.inv_du, ti0, n), leaveAt(s.gy0, s.inv_dw, tj0, n));
          const double t_below = (static_cast<double>(tile.max_height) - oz) * s.inv_dz;
          if (t_below >= t_tile) {  // above the whole tile
            s.t = t_tile + s.nudge;
            continue;
          }
          // Down to the tile's maximum, inside the tile (the level is kept: at most a
          // fraction of a level finer than the footprint there).
          t = s.t = t_below;
          gi = std::clamp(floorTexel(s.gx0 + t * s.du), ti0, ti0 + n - 1);
          gj = std::clamp(floorTexel(s.gy0 + t * s.dw), tj0, tj0 + n - 1);
        }
        s.tile = &tile;
        s.ti0 = ti0;
        s.tj0 = tj0;
        s.px0 = s.gx0 - static_cast<double>(ti0);
        s.py0 = s.gy0 - static_cast<double>(tj0);
        s.bx = static_cast<int>(gi - ti0) / kBlock;
        s.by = static_cast<int>(gj - tj0) / kBlock;
        s.tbx = (static_cast<double>((s.bx + s.up_x) * kBlock) - s.px0) * s.inv_du + s.inf_x;
        s.tby = (static_cast<double>((s.by + s.up_y) * kBlock) - s.py0) * s.inv_dw + s.inf_y;
        return true;
      }
      return false;
    };
    // Moves the ray from its block into the next one along it, which it enters at t_exit,
    // placing it again (locate) where that is in another tile or the footprint asks for a
    // coarser level. False when the march ends.
    auto nextBlock = [&](MarchState& s, double t_exit) {
      if (!(t_exit < s.t1)) return false;
      s.t = t_exit;
      const bool along_x = s.tbx <= s.tby;
      s.bx += along_x ? s.si : 0;
      s.by += along_x ? 0 : s.sj;
      s.tbx += along_x ? s.dtbx : 0.0;
      s.tby += along_x ? 0.0 : s.dtby;
      if (static_cast<unsigned>(s.bx) < static_cast<unsigned>(nb) &&
          static_cast<unsigned>(s.by) < static_cast<unsigned>(nb) && t_exit < s.t_level_up)
        return true;
      s.t = t_exit + s.nudge;
      return locate(s);
    };
    // Walks from s.t (in the block s.bx, s.by) over the blocks whose maximum the ray passes
    // above, block to block along the ray (a 2D DDA over blocks), until a block may hold the
    // surface: sets up the crossing of its cells (kCell), or ends the march (kDone).
    auto walk = [&](MarchState& s) {
      for (; s.guard < (1 << 22); ++s.guard) {
        const double t_exit = std::min(s.tbx, s.tby);
        const double t_leave = std::min(t_exit, s.t1);
        const double bmax = static_cast<double>(s.tile->block_max[static_cast<std::size_t>(s.by) * nb + s.bx]);
        if (oz + t_leave * s.dz <= bmax) {
          // Cross every cell of the block the ray meets from ta, in order (a 2D DDA).
          const double ta = std::max(s.t, (bmax - oz) * s.inv_dz);
          const int bi = s.bx * kBlock, bj = s.by * kBlock;
          // (Truncation is the floor here: only a rounding error can make the coordinate negative.)
          const int ci = std::clamp(static_cast<int>(s.px0 + ta * s.du), bi, bi + kBlock - 1);
          const int cj = std::clamp(static_cast<int>(s.py0 + ta * s.dw), bj, bj + kBlock - 1);
          s.ci = ci;
          s.cj = cj;
          s.h = s.tile->height.data();
          s.t_leave = t_leave;
          s.ta = ta;
          s.tx = (static_cast<double>(ci + s.up_x) - s.px0) * s.inv_du + s.inf_x;
          s.ty = (static_cast<double>(cj + s.up_y) - s.py0) * s.inv_dw + s.inf_y;
          s.mode = MarchState::kCell;
          return;
        }
        // Above everything in this block: on to the next.
        if (!nextBlock(s, t_exit)) break;
      }
      s.mode = MarchState::kDone;
    };
    // Looks at the current cell: the ray's crossing with its surface ends the march;
    // otherwise the ray moves to the next cell, or leaves the block.
    auto cell = [&](MarchState& s, SurfaceHit& hit) {
      const float* c = s.h + static_cast<std::size_t>(s.ci) * stride + s.cj;
      const double ta = s.ta;
      const double tb = std::min({s.tx, s.ty, s.t_leave});
      const float v00 = c[0], v10 = c[stride], v01 = c[1], v11 = c[stride + 1];
      const double cmax = static_cast<double>(std::max(std::max(v00, v10), std::max(v01, v11)));
      if (oz + tb * s.dz <= cmax) {
        // z - h over the cell, h = v00 + e10 u + e01 w + k u w, as a quadratic in tau = t - ta.
        const double ua = s.px0 + ta * s.du - static_cast<double>(s.ci);
        const double wa = s.py0 + ta * s.dw - static_cast<double>(s.cj);
        const double e10 = static_cast<double>(v10) - static_cast<double>(v00);
        const double e01 = static_cast<double>(v01) - static_cast<double>(v00);
        const double k = static_cast<double>(v00) - static_cast<double>(v10) - static_cast<double>(v01) +
                         static_cast<double>(v11);
        const double f0 = oz + ta * s.dz - (static_cast<double>(v00) + e10 * ua + e01 * wa + k * ua * wa);
        const double f1 = s.dz - (e10 + k * wa) * s.du - (e01 + k * ua) * s.dw;
        const double f2 = -k * s.du * s.dw;
        // f0 <= 0: below already (a level change, or the ray's start): the hit is at ta.
        const double tau = f0 <= 0.0 ? 0.0 : firstBilinearRoot(f0, f1, f2, std::max(tb - ta, 0.0));
        if (tau >= 0.0) {
          const double inv = inv_texel_[static_cast<std::size_t>(s.level)];
          hit.t = ta + tau;
          hit.dzdx = (e10 + k * (wa + tau * s.dw)) * inv;
          hit.dzdy = (e01 + k * (ua + tau * s.du)) * inv;
          s.mode = MarchState::kDone;
          return;
        }
      }
      if (tb < s.t_leave) {
        // To the next cell along x or y (without a branch: which comes first is a coin toss
        // for a diagonal ray).
        s.ta = tb;
        const bool along_x = s.tx <= s.ty;
        s.ci += along_x ? s.si : 0;
        s.cj += along_x ? 0 : s.sj;
        s.tx += along_x ? s.step_x : 0.0;
        s.ty += along_x ? 0.0 : s.step_y;
        // Still inside the block (leaving it otherwise: rounding at its edge).
        if (static_cast<unsigned>(s.ci - s.bx * kBlock) < static_cast<unsigned>(kBlock) &&
            static_cast<unsigned>(s.cj - s.by * kBlock) < static_cast<unsigned>(kBlock))
          return;
      }
      // Out of the block (t_leave is its exit unless the range ends inside it): on along the
      // blocks from there.
      ++s.guard;
      if (nextBlock(s, s.t_leave))
        walk(s);
      else
        s.mode = MarchState::kDone;
    };

    for (int i = 0; i < n_active; ++i) {
      MarchState& s = st[active[i]];
      if (locate(s))
        walk(s);
      else
        s.mode = MarchState::kDone;
    }
    // Round by round, each ray still marching takes one step: the rays' dependent chains
    // (address arithmetic, loads, the cell test) then overlap instead of adding up.
    while (n_active > 0) {
      int still = 0;
      for (int i = 0; i < n_active; ++i) {
        const int r = active[i];
        MarchState& s = st[r];
        if (s.mode == MarchState::kCell) cell(s, hits[base + r]);
        if (s.mode != MarchState::kDone) active[still++] = r;
      }
      n_active = still;
    }
  }
}

}  // namespace agrivo::sim
