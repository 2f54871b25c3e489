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
  if (tile_texels < 8 || tile_texels > 4096) return fail("tile_texels must be in [8, 4096]");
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
  auto t = std::make_shared<Tile>();
  t->albedo.resize(static_cast<std::size_t>(n) * n);
  t->height.resize(static_cast<std::size_t>(n) * n);
  const double texel = texel0_ * std::ldexp(1.0, level);
  TileRequest req;
  req.x0 = static_cast<double>(ix) * n * texel;
  req.y0 = static_cast<double>(iy) * n * texel;
  req.texel_m = texel;
  req.n = n;
  material_->fillTile(req, t->albedo.data(), t->height.data());
  t->last_epoch.store(epoch_.load());
  std::lock_guard<std::mutex> lock(mutex_);
  const auto [it, inserted] = tiles_.emplace(key, t);
  return it->second;
}

// ---------------------------------------------------------------------------------------

Terrain::Sampler::Sampler(const Terrain& terrain) : terrain_(terrain), slots_(256) {}

const Terrain::Tile& Terrain::Sampler::fetch(int level, std::int64_t ix, std::int64_t iy) {
  const std::size_t h = (static_cast<std::size_t>(ix) * 73856093u ^ static_cast<std::size_t>(iy) * 19349663u ^
                         static_cast<std::size_t>(level) * 83492791u) & (slots_.size() - 1);
  Slot& s = slots_[h];
  if (!s.tile || s.level != level || s.ix != ix || s.iy != iy) {
    s.tile = terrain_.tile(level, ix, iy);
    s.level = level;
    s.ix = ix;
    s.iy = iy;
  }
  return *s.tile;
}

double Terrain::Sampler::levelFor(double footprint_m) const {
  const double l = std::log2(std::max(footprint_m, 1e-12) / terrain_.texel0_);
  return std::clamp(l, 0.0, static_cast<double>(terrain_.options_.levels - 1));
}

float Terrain::Sampler::bilinear(int level, double x, double y, int channel) {
  const int n = terrain_.options_.tile_texels;
  const double texel = terrain_.texel0_ * std::ldexp(1.0, level);
  // Texel centres at (i + 0.5) * texel: continuous texel coordinate minus 0.5.
  const double gx = x / texel - 0.5, gy = y / texel - 0.5;
  const double fx0 = std::floor(gx), fy0 = std::floor(gy);
  const auto gi = static_cast<std::int64_t>(fx0), gj = static_cast<std::int64_t>(fy0);
  const float ax = static_cast<float>(gx - fx0), ay = static_cast<float>(gy - fy0);
  auto floordiv = [n](std::int64_t a) { return a >= 0 ? a / n : -((-a + n - 1) / n); };
  const std::int64_t tx = floordiv(gi), ty = floordiv(gj);
  const int li = static_cast<int>(gi - tx * n), lj = static_cast<int>(gj - ty * n);
  float v00, v10, v01, v11;
  if (li + 1 < n && lj + 1 < n) {  // fast path: all four texels in one tile
    const Tile& t = fetch(level, tx, ty);
    const float* d = channel == 0 ? t.albedo.data() : t.height.data();
    const float* r0 = d + static_cast<std::size_t>(lj) * n + li;
    v00 = r0[0];
    v10 = r0[1];
    v01 = r0[n];
    v11 = r0[n + 1];
  } else {
    auto texelValue = [&](std::int64_t i, std::int64_t j) {
      const std::int64_t ti = floordiv(i), tj = floordiv(j);
      const Tile& t = fetch(level, ti, tj);
      const std::size_t idx = static_cast<std::size_t>(j - tj * n) * n + static_cast<std::size_t>(i - ti * n);
      return channel == 0 ? t.albedo[idx] : t.height[idx];
    };
    v00 = texelValue(gi, gj);
    v10 = texelValue(gi + 1, gj);
    v01 = texelValue(gi, gj + 1);
    v11 = texelValue(gi + 1, gj + 1);
  }
  const float top = v00 + ax * (v10 - v00);
  const float bot = v01 + ax * (v11 - v01);
  return top + ay * (bot - top);
}

float Terrain::Sampler::albedo(double x, double y, double footprint_m) {
  const double l = levelFor(footprint_m);
  const int l0 = static_cast<int>(l);
  const float a = static_cast<float>(l - l0);
  const float v0 = bilinear(l0, x, y, 0);
  if (a < 1e-3f || l0 + 1 >= terrain_.options_.levels) return v0;
  const float v1 = bilinear(l0 + 1, x, y, 0);
  return v0 + a * (v1 - v0);
}

float Terrain::Sampler::height(double x, double y, int level) {
  if (terrain_.isFlat()) return static_cast<float>(terrain_.flatHeight());
  return bilinear(level, x, y, 1);
}

Eigen::Vector3d Terrain::Sampler::normal(double x, double y, double scale_m) {
  if (terrain_.isFlat()) return Eigen::Vector3d::UnitZ();
  const int level = static_cast<int>(std::floor(levelFor(scale_m)));
  const double h = std::max(scale_m, terrain_.texel0_ * std::ldexp(1.0, level));
  const double dzdx = static_cast<double>(bilinear(level, x + h, y, 1) - bilinear(level, x - h, y, 1)) / (2.0 * h);
  const double dzdy = static_cast<double>(bilinear(level, x, y + h, 1) - bilinear(level, x, y - h, 1)) / (2.0 * h);
  return Eigen::Vector3d(-dzdx, -dzdy, 1.0).normalized();
}

}  // namespace agrivo::sim
