// Procedural materials: a ground (noise fields, ripples, patches) plus layers of objects.

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <utility>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/material_shapes.h"

namespace agrivo::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

double smoothstep(double lo, double hi, double v) {
  const double u = std::clamp((v - lo) / (hi - lo), 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

double sinc(double z) { return std::abs(z) < 1e-8 ? 1.0 : std::sin(z) / z; }

FbmParams fbm(double wavelength_m, int octaves, double amplitude, double gain = 0.5) {
  FbmParams p;
  p.wavelength_m = wavelength_m;
  p.octaves = octaves;
  p.amplitude = amplitude;
  p.gain = gain;
  return p;
}

// ---- the ground: noise fields, darkening patches, ripples ----

struct Patches {
  FbmParams noise;     // unit-amplitude noise field
  double depth = 0.0;  // relative darkening where the field is high
  double lo = 0.2;     // smoothstep start (noise units)
  double hi = 0.6;     // smoothstep end (noise units)
};

struct Ripples {
  double wavelength_m = 0.0;  // 0: none
  double angle = 0.0;         // direction of the wave vector (rad)
  double height_m = 0.0;      // height amplitude (m)
  double albedo = 0.0;        // albedo amplitude (-)
  FbmParams warp;             // phase warp (periods)
};

struct GroundSpec {
  double base_albedo = 0.5;
  std::vector<FbmParams> albedo_noise;  // added to the albedo
  std::vector<Patches> patches;         // multiply the albedo by 1 - depth * s(noise)
  std::vector<FbmParams> height_noise;  // added to the height
  Ripples ripples;

  double heightBound() const {
    double b = std::abs(ripples.height_m);
    for (const FbmParams& p : height_noise) b += p.bound();
    return b;
  }
  double finestDetail() const {
    double f = 1.0;
    for (const FbmParams& p : albedo_noise) f = std::min(f, p.finestWavelength());
    for (const FbmParams& p : height_noise) f = std::min(f, p.finestWavelength());
    if (ripples.wavelength_m > 0.0) f = std::min(f, ripples.wavelength_m);
    return f;
  }

  void fill(const TileRequest& req, std::uint64_t seed, float* albedo, float* height) const {
    const std::size_t count = static_cast<std::size_t>(req.n) * static_cast<std::size_t>(req.n);
    std::fill(albedo, albedo + count, static_cast<float>(base_albedo));
    std::fill(height, height + count, 0.0f);
    std::uint64_t stream = 1;
    for (const FbmParams& p : albedo_noise) addFbm(req, p, seed, stream++, albedo);
    for (const FbmParams& p : height_noise) {
      if (req.need_height) addFbm(req, p, seed, 100 + stream, height);
      ++stream;  // the streams of the patches after it do not depend on need_height
    }
    for (const Patches& pa : patches) {
      const std::vector<float> f = fbmTile(req, pa.noise, seed, 200 + stream++);
      for (std::size_t k = 0; k < count; ++k) {
        albedo[k] *= static_cast<float>(1.0 - pa.depth * smoothstep(pa.lo, pa.hi, f[k]));
      }
    }
    if (ripples.wavelength_m > 0.0) {
      const std::vector<float> warp = fbmTile(req, ripples.warp, seed, 300);
      const double kx = kTwoPi * std::cos(ripples.angle) / ripples.wavelength_m;
      const double ky = kTwoPi * std::sin(ripples.angle) / ripples.wavelength_m;
      // Box average of sin(kx x + ky y + phase) over the texel: point value times
      // sinc(kx t / 2) sinc(ky t / 2) (exact for the unwarped wave).
      const double atten = sinc(0.5 * kx * req.texel_m) * sinc(0.5 * ky * req.texel_m);
      for (int j = 0; j < req.n; ++j) {
        const double y = req.y0 + (j + 0.5) * req.texel_m;
        for (int i = 0; i < req.n; ++i) {
          const double x = req.x0 + (i + 0.5) * req.texel_m;
          const std::size_t k = static_cast<std::size_t>(j) * req.n + i;
          const double s =
              atten * std::sin(kx * x + ky * y + kTwoPi * static_cast<double>(warp[k]));
          height[k] += static_cast<float>(ripples.height_m * s);
          albedo[k] += static_cast<float>(ripples.albedo * s);
        }
      }
    }
  }
};

// ---- the generic layered material ----

class LayeredMaterial final : public Material {
 public:
  LayeredMaterial(std::string name, GroundSpec ground, std::uint64_t seed,
                  std::vector<std::shared_ptr<const ShapeSource>> layers)
      : name_(std::move(name)), ground_(std::move(ground)), seed_(seed) {
    const double hb = ground_.heightBound();
    min_h_ = -hb;
    max_h_ = hb;
    finest_ = 0.5 * ground_.finestDetail();
    for (auto& src : layers) {
      min_h_ = std::min(min_h_, src->minObjectHeight());
      max_h_ = std::max(max_h_, src->maxObjectHeight());
      finest_ = std::min(finest_, 0.5 * src->smallestDetail());
      const LayerStats st = estimateLayerStats(*src);
      layers_.push_back({std::move(src), st});
    }
  }

  std::string name() const override { return name_; }
  double finestTexel() const override { return finest_; }
  double minHeight() const override { return min_h_ - kHeightBoundMargin; }
  double maxHeight() const override { return max_h_ + kHeightBoundMargin; }

  void fillTile(const TileRequest& req, float* albedo, float* height) const override {
    AGRIVO_CHECK(req.n > 0 && req.texel_m > 0.0, "invalid TileRequest n=" << req.n);
    AGRIVO_CHECK(albedo != nullptr && height != nullptr, "null output");
    ground_.fill(req, seed_, albedo, height);
    for (const Layer& layer : layers_) {
      drawShapeLayer(req, *layer.source, layer.stats, albedo, height);
    }
    const std::size_t count = static_cast<std::size_t>(req.n) * static_cast<std::size_t>(req.n);
    const float lo = static_cast<float>(min_h_), hi = static_cast<float>(max_h_);
    for (std::size_t k = 0; k < count; ++k) {
      albedo[k] = std::clamp(albedo[k], 0.0f, 1.0f);
      height[k] = std::clamp(height[k], lo, hi);  // guards float rounding only
    }
  }

 private:
  struct Layer {
    std::shared_ptr<const ShapeSource> source;
    LayerStats stats;
  };
  std::string name_;
  GroundSpec ground_;
  std::uint64_t seed_;
  std::vector<Layer> layers_;
  double min_h_ = 0.0, max_h_ = 0.0, finest_ = 1.0;
};

// ---- object sources ----

// The per-cell generator state: the cell's origin and a hash-seeded random stream.
struct CellContext {
  double x0, y0;
  CellRng rng;
  std::uint64_t id_base;
};

CellContext cellContext(std::uint64_t seed, std::uint64_t stream, std::int64_t ci, std::int64_t cj,
                        double cx, double cy) {
  const std::uint64_t h = hash2(mix64(seed ^ (stream * 0x9e3779b97f4a7c15ULL)), ci, cj);
  return {static_cast<double>(ci) * cx, static_cast<double>(cj) * cy, CellRng(h), h};
}

void setAngle(Shape& s, double angle) {
  s.cos_t = std::cos(angle);
  s.sin_t = std::sin(angle);
}

// Tape squares on a grid.
class TapeSource final : public ShapeSource {
 public:
  TapeSource(const TapeFloorParams& p, std::uint64_t seed) : p_(p), seed_(seed) {}
  double cellX() const override { return p_.grid_m; }
  double cellY() const override { return p_.grid_m; }
  double reach() const override { return 0.5 * p_.tape_size_m + p_.jitter_m; }
  double minObjectHeight() const override { return p_.tape_thickness_m; }
  double maxObjectHeight() const override { return p_.tape_thickness_m; }
  double smallestDetail() const override { return p_.tape_size_m; }
  void generate(std::int64_t ci, std::int64_t cj, std::vector<Shape>& out) const override {
    CellContext c = cellContext(seed_, 11, ci, cj, p_.grid_m, p_.grid_m);
    Shape s;
    s.rect = true;
    s.cx = c.x0 + p_.jitter_m * c.rng.uniform(-1.0, 1.0);
    s.cy = c.y0 + p_.jitter_m * c.rng.uniform(-1.0, 1.0);
    s.a = s.b = 0.5 * p_.tape_size_m;
    s.albedo = static_cast<float>(p_.tape_albedo);
    s.height = static_cast<float>(p_.tape_thickness_m);
    s.id = c.id_base;
    out.push_back(s);
  }

 private:
  TapeFloorParams p_;
  std::uint64_t seed_;
};

// Elliptic blobs uniformly placed inside their cells: stones, clods, aggregate grains, dots.
struct BlobSpec {
  double density = 1000.0;  // objects per m^2
  double min_d = 0.005;     // diameter range (m)
  double max_d = 0.03;
  double min_aspect = 0.6;  // minor / major axis ratio, lower end
  double albedo_lo = 0.3;   // albedo (or factor) range
  double albedo_hi = 0.6;
  bool multiply = false;
  double shade = 0.0;       // rim darkening
  double dome_ratio = 0.0;  // dome = ratio * minor semi-axis ...
  double dome_lo = 0.0;     // ... or uniform in [dome_lo, dome_hi] when dome_hi > 0
  double dome_hi = 0.0;
  double max_dome = 1.0;     // cap (m)
  double per_cell = 2.0;     // mean objects per cell
  double probability = 1.0;  // probability that a cell holds objects at all
  bool key_by_height = false;
  std::uint64_t stream = 20;
};

class BlobSource final : public ShapeSource {
 public:
  BlobSource(const BlobSpec& b, std::uint64_t seed)
      : b_(b), seed_(seed), cell_(std::sqrt(b.per_cell * b.probability / b.density)) {}
  double cellX() const override { return cell_; }
  double cellY() const override { return cell_; }
  double reach() const override { return 0.5 * b_.max_d; }
  double minObjectHeight() const override { return 0.0; }
  double maxObjectHeight() const override {
    const double d = b_.dome_hi > 0.0 ? b_.dome_hi : b_.dome_ratio * 0.5 * b_.max_d;
    return std::min(d, b_.max_dome);
  }
  double smallestDetail() const override { return b_.min_d * b_.min_aspect; }
  void generate(std::int64_t ci, std::int64_t cj, std::vector<Shape>& out) const override {
    CellContext c = cellContext(seed_, b_.stream, ci, cj, cell_, cell_);
    if (c.rng.uniform() >= b_.probability) return;
    const int max_count = static_cast<int>(std::ceil(2.0 * b_.per_cell));
    // Mean per_cell: a uniform count in [0, 2 per_cell] rounded through a random threshold.
    const int count = std::min(
        max_count, static_cast<int>(std::floor(c.rng.uniform(0.0, 2.0 * b_.per_cell) + 0.5)));
    for (int k = 0; k < count; ++k) {
      Shape s;
      const double d = c.rng.uniform(b_.min_d, b_.max_d);
      s.a = 0.5 * d;
      s.b = s.a * c.rng.uniform(b_.min_aspect, 1.0);
      s.cx = c.x0 + c.rng.uniform() * cell_;
      s.cy = c.y0 + c.rng.uniform() * cell_;
      const double angle = c.rng.uniform(0.0, std::numbers::pi);
      if (b_.min_aspect < 1.0) setAngle(s, angle);  // circles stay unrotated: exact coverage
      s.albedo = static_cast<float>(c.rng.uniform(b_.albedo_lo, b_.albedo_hi));
      s.multiply = b_.multiply;
      s.shade = static_cast<float>(b_.shade);
      const double dome = b_.dome_hi > 0.0
                              ? std::min(c.rng.uniform(b_.dome_lo, b_.dome_hi), 1.6 * s.a)
                              : b_.dome_ratio * s.b;
      s.dome = static_cast<float>(std::min(dome, b_.max_dome));
      s.key = b_.key_by_height ? static_cast<double>(s.dome) : c.rng.uniform();
      s.id = c.id_base + static_cast<std::uint64_t>(k);
      out.push_back(s);
    }
  }

 private:
  BlobSpec b_;
  std::uint64_t seed_;
  double cell_;
};

// Sugar-beet rosettes, one plant per (row, plant position) cell.
class BeetSource final : public ShapeSource {
 public:
  BeetSource(const SugarBeetParams& p, std::uint64_t seed) : p_(p), seed_(seed) {
    AGRIVO_CHECK(p.row_offset_m - p.position_jitter_m >= 0.0 &&
                     p.row_offset_m + p.position_jitter_m < p.row_spacing_m &&
                     p.position_jitter_m < 0.5 * p.plant_spacing_m,
                 "SugarBeetParams: plants must stay inside their row cell");
    AGRIVO_CHECK(p.min_leaves >= 1 && p.max_leaves >= p.min_leaves, "SugarBeetParams: leaves");
  }
  double cellX() const override { return p_.row_spacing_m; }
  double cellY() const override { return p_.plant_spacing_m; }
  double reach() const override { return kPetiole + p_.max_leaf_length_m; }
  double minObjectHeight() const override { return p_.min_leaf_height_m; }
  double maxObjectHeight() const override { return p_.max_leaf_height_m; }
  double smallestDetail() const override { return p_.min_leaf_length_m * p_.leaf_width_ratio; }
  void generate(std::int64_t ci, std::int64_t cj, std::vector<Shape>& out) const override {
    CellContext c = cellContext(seed_, 31, ci, cj, p_.row_spacing_m, p_.plant_spacing_m);
    if (c.rng.uniform() >= p_.emergence) return;
    const double px = c.x0 + p_.row_offset_m + p_.position_jitter_m * c.rng.uniform(-1.0, 1.0);
    const double py =
        c.y0 + 0.5 * p_.plant_spacing_m + p_.position_jitter_m * c.rng.uniform(-1.0, 1.0);
    const int leaves = c.rng.uniformInt(p_.min_leaves, p_.max_leaves);
    const double phase = c.rng.uniform(0.0, kTwoPi);
    const double size = c.rng.uniform(0.6, 1.0);  // plant vigour: scales its leaf lengths
    for (int k = 0; k < leaves; ++k) {
      const double ang = phase + kTwoPi * k / leaves + c.rng.uniform(-0.25, 0.25);
      const double len =
          std::max(p_.min_leaf_length_m,
                   size * c.rng.uniform(p_.min_leaf_length_m, p_.max_leaf_length_m) / 0.8);
      Shape s;
      s.a = 0.5 * std::min(len, p_.max_leaf_length_m);
      s.b = s.a * p_.leaf_width_ratio * c.rng.uniform(0.85, 1.0);
      setAngle(s, ang);
      s.cx = px + (kPetiole + s.a) * s.cos_t;
      s.cy = py + (kPetiole + s.a) * s.sin_t;
      s.albedo = static_cast<float>(c.rng.uniform(p_.min_leaf_albedo, p_.max_leaf_albedo));
      s.shade = 0.1f;
      s.height = static_cast<float>(c.rng.uniform(p_.min_leaf_height_m, p_.max_leaf_height_m));
      s.key = static_cast<double>(s.height);
      s.id = c.id_base + static_cast<std::uint64_t>(k);
      out.push_back(s);
    }
  }

 private:
  static constexpr double kPetiole = 0.006;  // leaf base distance from the plant centre (m)
  SugarBeetParams p_;
  std::uint64_t seed_;
};

// Grass blades: thin ellipses leaning around one direction.
class BladeSource final : public ShapeSource {
 public:
  BladeSource(const GrassParams& p, std::uint64_t seed)
      : p_(p),
        seed_(seed),
        cell_(std::sqrt(kPerCell / p.blades_per_m2)),
        lean_(hashToUnit(mix64(seed ^ 0x51ed2701ULL)) * std::numbers::pi) {}
  double cellX() const override { return cell_; }
  double cellY() const override { return cell_; }
  double reach() const override { return 0.5 * p_.max_blade_length_m; }
  double minObjectHeight() const override { return p_.min_height_m; }
  double maxObjectHeight() const override { return p_.max_height_m; }
  double smallestDetail() const override { return p_.min_blade_width_m; }
  void generate(std::int64_t ci, std::int64_t cj, std::vector<Shape>& out) const override {
    CellContext c = cellContext(seed_, 41, ci, cj, cell_, cell_);
    const int count =
        c.rng.uniformInt(static_cast<int>(kPerCell) - 2, static_cast<int>(kPerCell) + 2);
    for (int k = 0; k < count; ++k) {
      Shape s;
      s.a = 0.5 * c.rng.uniform(p_.min_blade_length_m, p_.max_blade_length_m);
      s.b = 0.5 * c.rng.uniform(p_.min_blade_width_m, p_.max_blade_width_m);
      s.cx = c.x0 + c.rng.uniform() * cell_;
      s.cy = c.y0 + c.rng.uniform() * cell_;
      setAngle(s, lean_ + p_.lean_spread_rad * c.rng.uniform(-1.0, 1.0));
      s.albedo = static_cast<float>(c.rng.uniform(p_.min_albedo, p_.max_albedo));
      s.shade = 0.3f;
      s.height = static_cast<float>(c.rng.uniform(p_.min_height_m, p_.max_height_m));
      s.key = static_cast<double>(s.height);
      s.id = c.id_base + static_cast<std::uint64_t>(k);
      out.push_back(s);
    }
  }

 private:
  static constexpr double kPerCell = 4.0;
  GrassParams p_;
  std::uint64_t seed_;
  double cell_;
  double lean_;
};

// Weeds: rosettes, grass-like tufts or round-leaved plants, at most one per cell.
class WeedSource final : public ShapeSource {
 public:
  WeedSource(const WeedParams& p, std::uint64_t seed)
      : p_(p), seed_(seed), cell_(std::sqrt(kProbability / p.weeds_per_m2)) {}
  double cellX() const override { return cell_; }
  double cellY() const override { return cell_; }
  double reach() const override { return p_.max_size_m; }
  double minObjectHeight() const override { return p_.min_height_m; }
  double maxObjectHeight() const override { return p_.max_height_m; }
  double smallestDetail() const override { return 0.002; }
  void generate(std::int64_t ci, std::int64_t cj, std::vector<Shape>& out) const override {
    CellContext c = cellContext(seed_, 51, ci, cj, cell_, cell_);
    if (c.rng.uniform() >= kProbability) return;
    const double px = c.x0 + c.rng.uniform() * cell_;
    const double py = c.y0 + c.rng.uniform() * cell_;
    const double size = c.rng.uniform(p_.min_size_m, p_.max_size_m);
    const double h0 = c.rng.uniform(p_.min_height_m, p_.max_height_m);
    const double alb = c.rng.uniform(p_.min_albedo, p_.max_albedo);
    const int type = c.rng.uniformInt(0, 2);
    const double phase = c.rng.uniform(0.0, kTwoPi);
    int leaves = 0;
    double len = 0.0, width = 0.0, spread = 0.0;
    if (type == 0) {  // rosette
      leaves = c.rng.uniformInt(4, 8);
      len = size;
      width = c.rng.uniform(0.3, 0.5);
      spread = kTwoPi;
    } else if (type == 1) {  // grass-like tuft
      leaves = c.rng.uniformInt(6, 12);
      len = size;
      width = 0.0;  // fixed 2 mm blades
      spread = c.rng.uniform(1.0, 2.5);
    } else {  // round leaves (clover-like)
      leaves = c.rng.uniformInt(3, 5);
      len = 0.6 * size;
      width = 0.9;
      spread = kTwoPi;
    }
    for (int k = 0; k < leaves; ++k) {
      Shape s;
      const double ang = phase + spread * (k + 0.5) / leaves + c.rng.uniform(-0.2, 0.2);
      const double l = len * c.rng.uniform(0.6, 1.0);
      s.a = 0.5 * l;
      s.b = width > 0.0 ? s.a * width : 0.001;
      setAngle(s, ang);
      s.cx = px + s.a * s.cos_t;
      s.cy = py + s.a * s.sin_t;
      s.albedo = static_cast<float>(std::clamp(alb * c.rng.uniform(0.9, 1.1), 0.0, 1.0));
      s.shade = 0.15f;
      s.height = static_cast<float>(
          std::clamp(h0 * c.rng.uniform(0.8, 1.2), p_.min_height_m, p_.max_height_m));
      s.key = static_cast<double>(s.height);
      s.id = c.id_base + static_cast<std::uint64_t>(k);
      out.push_back(s);
    }
  }

 private:
  static constexpr double kProbability = 0.6;
  WeedParams p_;
  std::uint64_t seed_;
  double cell_;
};

// ---- grounds ----

GroundSpec soilGround(const SoilParams& p, double albedo) {
  GroundSpec g;
  g.base_albedo = albedo;
  g.albedo_noise.push_back(fbm(p.texture_wavelength_m, 6, p.texture_amplitude, 0.6));
  Patches moist;
  moist.noise = fbm(p.moist_wavelength_m, 3, 1.0);
  moist.depth = p.moist_depth;
  moist.lo = 0.0;
  moist.hi = 0.5;
  g.patches.push_back(moist);
  g.height_noise.push_back(fbm(0.1, 6, p.roughness_m, 0.55));
  return g;
}

void addSoilLayers(const SoilParams& p, std::uint64_t seed,
                   std::vector<std::shared_ptr<const ShapeSource>>& layers) {
  if (p.clods_per_m2 > 0.0) {
    BlobSpec clods;
    clods.density = p.clods_per_m2;
    clods.min_d = p.min_clod_m;
    clods.max_d = p.max_clod_m;
    clods.min_aspect = 0.6;
    clods.albedo_lo = 0.8;  // factors on the soil below (drier tops a little lighter)
    clods.albedo_hi = 1.4;
    clods.multiply = true;
    clods.shade = 0.3;
    clods.dome_lo = p.min_clod_height_m;
    clods.dome_hi = p.max_clod_height_m;
    clods.max_dome = p.max_clod_height_m;
    clods.key_by_height = true;
    clods.stream = 21;
    layers.push_back(std::make_shared<BlobSource>(clods, seed));
  }
  if (p.stones_per_m2 > 0.0) {
    BlobSpec stones;
    stones.density = p.stones_per_m2;
    stones.min_d = 0.003;
    stones.max_d = p.max_stone_m;
    stones.albedo_lo = 0.25;
    stones.albedo_hi = 0.45;
    stones.shade = 0.3;
    stones.dome_ratio = 0.6;
    stones.max_dome = 0.005;
    stones.per_cell = 1.0;
    stones.probability = 0.5;
    stones.stream = 22;
    layers.push_back(std::make_shared<BlobSource>(stones, seed));
  }
}

void checkUnit(double v, const char* what) {
  if (!(v >= 0.0 && v <= 1.0)) throw InvalidArgument(std::string(what) + " must be in [0, 1]");
}
void checkPositive(double v, const char* what) {
  if (!(v > 0.0)) throw InvalidArgument(std::string(what) + " must be > 0");
}

}  // namespace

MaterialPtr makeTapeFloor(const TapeFloorParams& p, std::uint64_t seed) {
  checkPositive(p.grid_m, "TapeFloorParams::grid_m");
  checkPositive(p.tape_size_m, "TapeFloorParams::tape_size_m");
  if (p.tape_size_m + 2.0 * p.jitter_m >= p.grid_m || p.jitter_m < 0.0) {
    throw InvalidArgument("TapeFloorParams: marks must not overlap (tape + 2 jitter < grid)");
  }
  checkUnit(p.tape_albedo, "TapeFloorParams::tape_albedo");
  checkUnit(p.floor_albedo, "TapeFloorParams::floor_albedo");
  GroundSpec g;
  g.base_albedo = p.floor_albedo;
  g.albedo_noise.push_back(fbm(p.mottle_wavelength_m, 3, p.mottle_amplitude));
  g.albedo_noise.push_back(fbm(p.grain_wavelength_m, 2, p.grain_amplitude));
  std::vector<std::shared_ptr<const ShapeSource>> layers{std::make_shared<TapeSource>(p, seed)};
  return std::make_shared<LayeredMaterial>("tape_floor", g, seed, std::move(layers));
}

MaterialPtr makeConcrete(const ConcreteParams& p, std::uint64_t seed) {
  checkUnit(p.albedo, "ConcreteParams::albedo");
  checkPositive(p.aggregate_size_m, "ConcreteParams::aggregate_size_m");
  GroundSpec g;
  g.base_albedo = p.albedo;
  g.albedo_noise.push_back(fbm(p.mottle_wavelength_m, 5, p.mottle_amplitude, 0.55));
  g.albedo_noise.push_back(fbm(p.speckle_wavelength_m, 2, p.speckle_amplitude));
  Patches stains;
  stains.noise = fbm(p.stain_wavelength_m, 3, 1.0);
  stains.depth = p.stain_depth;
  stains.lo = 0.35;
  stains.hi = 0.7;
  g.patches.push_back(stains);
  g.height_noise.push_back(fbm(0.004, 2, p.roughness_m));
  std::vector<std::shared_ptr<const ShapeSource>> layers;
  if (p.aggregate_per_m2 > 0.0) {
    BlobSpec agg;
    agg.density = p.aggregate_per_m2;
    agg.min_d = 0.3 * p.aggregate_size_m;
    agg.max_d = p.aggregate_size_m;
    agg.albedo_lo = 1.0 - p.aggregate_contrast / p.albedo;
    agg.albedo_hi = 1.0 + p.aggregate_contrast / p.albedo;
    agg.multiply = true;
    agg.dome_ratio = 0.1;
    agg.max_dome = 3e-4;
    agg.stream = 23;
    layers.push_back(std::make_shared<BlobSource>(agg, seed));
  }
  return std::make_shared<LayeredMaterial>("concrete", g, seed, std::move(layers));
}

MaterialPtr makeSand(const SandParams& p, std::uint64_t seed) {
  checkUnit(p.albedo, "SandParams::albedo");
  GroundSpec g;
  g.base_albedo = p.albedo;
  g.albedo_noise.push_back(fbm(p.grain_wavelength_m, 2, p.grain_amplitude));
  g.albedo_noise.push_back(fbm(0.3, 4, p.mottle_amplitude));
  g.height_noise.push_back(fbm(0.02, 4, p.roughness_m));
  if (p.ripple_wavelength_m > 0.0) {
    g.ripples.wavelength_m = p.ripple_wavelength_m;
    g.ripples.angle = hashToUnit(mix64(seed ^ 0xa11ce5ULL)) * std::numbers::pi;
    g.ripples.height_m = p.ripple_height_m;
    g.ripples.albedo = p.ripple_albedo;
    g.ripples.warp = fbm(8.0 * p.ripple_wavelength_m, 3, p.ripple_warp);
  }
  return std::make_shared<LayeredMaterial>("sand", g, seed,
                                           std::vector<std::shared_ptr<const ShapeSource>>{});
}

MaterialPtr makeGravel(const GravelParams& p, std::uint64_t seed) {
  checkPositive(p.min_stone_m, "GravelParams::min_stone_m");
  if (p.max_stone_m < p.min_stone_m) throw InvalidArgument("GravelParams: max < min stone");
  checkPositive(p.stones_per_m2, "GravelParams::stones_per_m2");
  GroundSpec g;
  g.base_albedo = p.gap_albedo;
  g.albedo_noise.push_back(fbm(0.01, 2, 0.03));
  BlobSpec stones;
  stones.density = p.stones_per_m2;
  stones.min_d = p.min_stone_m;
  stones.max_d = p.max_stone_m;
  stones.min_aspect = p.min_aspect;
  stones.albedo_lo = p.min_albedo;
  stones.albedo_hi = p.max_albedo;
  stones.shade = p.rim_shade;
  stones.dome_ratio = p.dome_ratio;
  stones.max_dome = p.max_dome_m;
  stones.stream = 24;
  std::vector<std::shared_ptr<const ShapeSource>> layers{
      std::make_shared<BlobSource>(stones, seed)};
  return std::make_shared<LayeredMaterial>("gravel", g, seed, std::move(layers));
}

MaterialPtr makeLatheDots(const LatheDotsParams& p, std::uint64_t seed) {
  checkPositive(p.min_dot_radius_m, "LatheDotsParams::min_dot_radius_m");
  if (2.0 * p.max_dot_radius_m >= p.dot_spacing_m || p.max_dot_radius_m < p.min_dot_radius_m) {
    throw InvalidArgument("LatheDotsParams: dots must fit their cells (2 r_max < spacing)");
  }
  GroundSpec g;
  g.base_albedo = p.background_albedo;
  g.albedo_noise.push_back(fbm(0.02, 3, p.paper_noise));
  BlobSpec dots;
  dots.min_d = 2.0 * p.min_dot_radius_m;
  dots.max_d = 2.0 * p.max_dot_radius_m;
  dots.min_aspect = 1.0;
  dots.albedo_lo = dots.albedo_hi = p.dot_albedo;
  dots.per_cell = 1.0;
  dots.probability = p.dot_probability;
  // one dot per cell: density so that the cell is dot_spacing
  dots.density = dots.per_cell * dots.probability / (p.dot_spacing_m * p.dot_spacing_m);
  dots.stream = 25;
  std::vector<std::shared_ptr<const ShapeSource>> layers{std::make_shared<BlobSource>(dots, seed)};
  return std::make_shared<LayeredMaterial>("lathe_dots", g, seed, std::move(layers));
}

MaterialPtr makeField(const FieldParams& p, std::uint64_t seed) {
  std::vector<std::shared_ptr<const ShapeSource>> layers;
  GroundSpec g;
  std::string name;
  if (p.grass_ground) {
    g = soilGround(p.soil, p.grass.ground_albedo);
    layers.push_back(std::make_shared<BladeSource>(p.grass, seed));
    name = "grass";
  } else {
    g = soilGround(p.soil, p.soil.albedo);
    addSoilLayers(p.soil, seed, layers);
    name = "soil";
  }
  if (p.weeds) {
    checkPositive(p.weed.weeds_per_m2, "WeedParams::weeds_per_m2");
    layers.push_back(std::make_shared<WeedSource>(p.weed, seed));
    name = p.grass_ground ? "grass_weeds" : "weeds";
  }
  if (p.sugar_beet) {
    layers.push_back(std::make_shared<BeetSource>(p.beet, seed));
    name = p.grass_ground ? "sugar_beet_grass" : (p.weeds ? "sugar_beet_weeds" : "sugar_beet");
  }
  return std::make_shared<LayeredMaterial>(name, g, seed, std::move(layers));
}

}  // namespace agrivo::sim
