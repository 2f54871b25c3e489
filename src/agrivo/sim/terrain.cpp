#include "agrivo/sim/terrain.h"

#include <algorithm>
#include <cmath>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"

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

Eigen::Vector3d Terrain::Sampler::normal(double x, double y, double scale_m) {
  if (terrain_.isFlat()) return Eigen::Vector3d::UnitZ();
  const int level = static_cast<int>(levelFor(scale_m));  // >= 0: truncation is floor
  // Gradient of the bilinear surface at (x, y): one cell, four texels.
  Cell c;
  heightCell(level, x, y, &c);
  const double inv = inv_texel_[static_cast<std::size_t>(level)];
  const double v00 = c.v00, v10 = c.v10, v01 = c.v01, v11 = c.v11;
  const double dzdx = ((v10 - v00) * (1.0 - c.w) + (v11 - v01) * c.w) * inv;
  const double dzdy = ((v01 - v00) * (1.0 - c.u) + (v11 - v10) * c.u) * inv;
  return Eigen::Vector3d(-dzdx, -dzdy, 1.0).normalized();
}

}  // namespace agrivo::sim
