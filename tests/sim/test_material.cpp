// Tests of the procedural ground materials: determinism, tile independence, band limit,
// height bounds and the physical features each surface must have.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <thread>
#include <vector>

#include "agrivo/core/error.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/material_noise.h"
#include "agrivo/sim/material_shapes.h"

namespace agrivo::sim {
namespace {

struct Tile {
  int n = 0;
  std::vector<float> albedo, height;
  float a(int i, int j) const { return albedo[static_cast<std::size_t>(j) * n + i]; }
  float h(int i, int j) const { return height[static_cast<std::size_t>(j) * n + i]; }
};

Tile fill(const Material& m, double x0, double y0, double texel, int n) {
  Tile t;
  t.n = n;
  t.albedo.assign(static_cast<std::size_t>(n) * n, -1.0f);
  t.height.assign(static_cast<std::size_t>(n) * n, -1.0f);
  m.fillTile({x0, y0, texel, n}, t.albedo.data(), t.height.data());
  return t;
}

double mean(const std::vector<float>& v) {
  double s = 0.0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double stddev(const std::vector<float>& v) {
  const double m = mean(v);
  double s = 0.0;
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

// RMS difference between the coarse tile and the 2x2 box-downsample of the fine tile.
double downsampleRms(const std::vector<float>& fine, const std::vector<float>& coarse, int nc) {
  const int nf = 2 * nc;
  double s = 0.0;
  for (int j = 0; j < nc; ++j) {
    for (int i = 0; i < nc; ++i) {
      const auto f = [&](int a, int b) {
        return static_cast<double>(fine[static_cast<std::size_t>(2 * j + b) * nf + 2 * i + a]);
      };
      const double d = 0.25 * (f(0, 0) + f(1, 0) + f(0, 1) + f(1, 1)) -
                       static_cast<double>(coarse[static_cast<std::size_t>(j) * nc + i]);
      s += d * d;
    }
  }
  return std::sqrt(s / (nc * nc));
}

// A texel size that shows each material's detail while keeping tiles fast.
double workingTexel(const Material& m) { return std::max(m.finestTexel(), 5e-4); }

TEST(MaterialFactory, AllNamesBuildWithHonestBounds) {
  const std::vector<std::string> names = materialNames();
  EXPECT_EQ(names.size(), 11u);
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const MaterialPtr m = makeMaterial(name, 7);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->name(), name);
    EXPECT_GT(m->finestTexel(), 0.0);
    EXPECT_LT(m->finestTexel(), 0.01);
    EXPECT_LE(m->minHeight(), m->maxHeight());
  }
  EXPECT_THROW(makeMaterial("no_such_surface", 1), InvalidArgument);
  EXPECT_THROW(makeMaterial("photo", 1), InvalidArgument);
  const MaterialPtr uneven = makeMaterial("sugar_beet_weeds_uneven", 3);
  EXPECT_EQ(uneven->name(), "sugar_beet_weeds_uneven");
  EXPECT_LT(uneven->minHeight(), -0.05);
}

TEST(MaterialFactory, DeterministicAndSeedDependent) {
  for (const std::string& name : materialNames()) {
    SCOPED_TRACE(name);
    const MaterialPtr m1 = makeMaterial(name, 11);
    const MaterialPtr m1b = makeMaterial(name, 11);
    const MaterialPtr m2 = makeMaterial(name, 12);
    const double t = 2e-3;
    const Tile a = fill(*m1, 0.3, -0.7, t, 64);
    const Tile b = fill(*m1b, 0.3, -0.7, t, 64);
    const Tile c = fill(*m2, 0.3, -0.7, t, 64);
    EXPECT_EQ(a.albedo, b.albedo);
    EXPECT_EQ(a.height, b.height);
    double diff = 0.0;
    for (std::size_t k = 0; k < a.albedo.size(); ++k) {
      diff += std::abs(static_cast<double>(a.albedo[k]) - static_cast<double>(c.albedo[k]));
    }
    EXPECT_GT(diff / static_cast<double>(a.albedo.size()), 1e-3) << "seed has no effect";
  }
}

TEST(MaterialFactory, AlbedoIsTheSameWhenHeightsAreNotAskedFor) {
  // TileRequest::need_height = false (a terrain rendered as a plane) may skip height-only work
  // but must leave the albedo as it is, at fine and coarse texels.
  for (const std::string& name : materialNames()) {
    SCOPED_TRACE(name);
    const MaterialPtr m = makeMaterial(name, 5);
    for (const double t : {1e-3, 8e-3}) {
      const int n = 64;
      std::vector<float> a1(static_cast<std::size_t>(n) * n), h1(a1.size()), a2(a1.size()), h2(a1.size());
      TileRequest req{0.21, -0.4, t, n};
      m->fillTile(req, a1.data(), h1.data());
      req.need_height = false;
      m->fillTile(req, a2.data(), h2.data());
      EXPECT_EQ(a1, a2) << "texel " << t;
    }
  }
}

TEST(MaterialFactory, TilesAreIndependentOfTheirNeighbours) {
  for (const std::string& name : materialNames()) {
    SCOPED_TRACE(name);
    const MaterialPtr m = makeMaterial(name + "_uneven", 5);
    for (const double t : {workingTexel(*m), 4e-3}) {
      for (const double x0 : {-0.05, 1234.5}) {
        const double y0 = -0.1;
        const Tile big = fill(*m, x0, y0, t, 64);
        const int di = 17, dj = 9, ns = 32;
        const Tile sub = fill(*m, x0 + di * t, y0 + dj * t, t, ns);
        double worst_a = 0.0, worst_h = 0.0;
        for (int j = 0; j < ns; ++j) {
          for (int i = 0; i < ns; ++i) {
            worst_a = std::max(worst_a,
                               static_cast<double>(std::abs(sub.a(i, j) - big.a(i + di, j + dj))));
            worst_h = std::max(worst_h,
                               static_cast<double>(std::abs(sub.h(i, j) - big.h(i + di, j + dj))));
          }
        }
        EXPECT_LT(worst_a, 1e-6) << "t=" << t << " x0=" << x0;
        EXPECT_LT(worst_h, 1e-6) << "t=" << t << " x0=" << x0;
      }
    }
  }
}

// The coarse tile (texel 2t) must match the 2x2 box-downsample of the fine tile (texel t).
// Tolerances (albedo RMS, height RMS in m) per material; the noise is exact box averages,
// the residual comes from object edges (rotated-square approximation, compositing order).
TEST(MaterialBandLimit, CoarseTileIsTheBoxAverageOfTheFineTile) {
  const std::map<std::string, std::pair<double, double>> tolerance = {
      {"tape_floor", {0.003, 1e-6}},
      {"concrete", {0.004, 2e-5}},
      {"sand", {0.002, 5e-5}},
      {"gravel", {0.02, 3e-4}},
      {"soil", {0.01, 4e-4}},
      {"sugar_beet", {0.015, 1.5e-3}},
      {"sugar_beet_grass", {0.025, 2.5e-3}},
      {"sugar_beet_weeds", {0.015, 1.5e-3}},
      {"grass", {0.025, 2.5e-3}},
      {"weeds", {0.01, 5e-4}},
      {"lathe_dots", {0.02, 1e-6}}};
  for (const std::string& name : materialNames()) {
    SCOPED_TRACE(name);
    const MaterialPtr m = makeMaterial(name, 21);
    for (const double t : {workingTexel(*m), 2e-3}) {
      const int nc = 48;
      const Tile fine = fill(*m, 0.11, 0.07, t, 2 * nc);
      const Tile coarse = fill(*m, 0.11, 0.07, 2 * t, nc);
      const double ra = downsampleRms(fine.albedo, coarse.albedo, nc);
      const double rh = downsampleRms(fine.height, coarse.height, nc);
      EXPECT_LT(ra, tolerance.at(name).first)
          << "t=" << t << " albedo std " << stddev(coarse.albedo);
      EXPECT_LT(rh, tolerance.at(name).second)
          << "t=" << t << " height std " << stddev(coarse.height);
    }
  }
}

TEST(MaterialBandLimit, PointSampledEdgesWouldFail) {
  // The tape edge falls in the middle of a texel: a band-limited texel is half tape, half
  // floor; a point sample would be either.
  TapeFloorParams p;
  p.mottle_amplitude = 0.0;
  p.grain_amplitude = 0.0;
  const MaterialPtr m = makeTapeFloor(p, 1);
  const double t = 0.002;
  // Texel 0 spans [0.0125 - t/2, 0.0125 + t/2]: the mark's right edge at x = 0.0125.
  const Tile tile = fill(*m, 0.0125 - 0.5 * t, -0.5 * t, t, 4);
  EXPECT_NEAR(tile.a(0, 0), 0.5 * (p.tape_albedo + p.floor_albedo), 1e-4);
  EXPECT_NEAR(tile.h(0, 0), 0.5 * p.tape_thickness_m, 1e-7);
}

TEST(MaterialNoise, FbmCoarseIsBoxAverageAndBounded) {
  FbmParams p;
  p.wavelength_m = 0.05;
  p.octaves = 5;
  p.amplitude = 1.0;
  const double t = p.finestWavelength() * kFbmDropRatio * 8.0;  // no octave dropped at 2t
  const int nc = 64;
  const std::vector<float> fine = fbmTile({0.3, -2.0, t, 2 * nc}, p, 3, 0);
  const std::vector<float> coarse = fbmTile({0.3, -2.0, 2 * t, nc}, p, 3, 0);
  EXPECT_LT(downsampleRms(fine, coarse, nc), 1e-5);  // exact up to float rounding
  for (float v : fine) EXPECT_LE(std::abs(v), p.bound());
  EXPECT_GT(stddev(fine), 0.1);
  // Far away (beyond any table size) the values differ: no repetition.
  const std::vector<float> far = fbmTile({0.3 + 100.0 * 1024, -2.0, t, 2 * nc}, p, 3, 0);
  EXPECT_NE(far, fine);
}

// The lattice values in lanes (AVX-512 where the CPU has it) are the one-by-one values to the
// bit: every count up to three lane widths, lattice indices either side of 0 and near the
// 64-bit ends, and many seeds.
TEST(MaterialNoise, LatticeRowsInLanesAreTheOneByOneValues) {
  std::vector<float> lanes(40), each(40);
  const std::int64_t starts[] = {0, -17, -3, 123456789, -987654321012LL, (std::int64_t{1} << 62) - 5};
  int compared = 0;
  for (std::uint64_t seed : {0ULL, 1ULL, 0x9e3779b97f4a7c15ULL, ~0ULL}) {
    for (std::int64_t a0 : starts) {
      for (std::int64_t b : {std::int64_t{0}, std::int64_t{-1}, std::int64_t{77}}) {
        for (int count = 0; count <= 24; ++count) {
          std::fill(lanes.begin(), lanes.end(), 9.f);
          std::fill(each.begin(), each.end(), 9.f);
          latticeRow(seed, a0, b, count, lanes.data());
          latticeRow(seed, a0, b, count, each.data(), false);
          ASSERT_EQ(lanes, each) << "seed " << seed << " a0 " << a0 << " b " << b << " count " << count;
          for (int a = 0; a < count; ++a) {
            const auto expected = static_cast<float>(2.0 * hashToUnit(hash2(seed, a0 + a, b)) - 1.0);
            ASSERT_EQ(each[static_cast<std::size_t>(a)], expected);
          }
          EXPECT_EQ(lanes[static_cast<std::size_t>(count)], 9.f);  // nothing written beyond
          ++compared;
        }
      }
    }
  }
  EXPECT_EQ(compared, 4 * 6 * 3 * 25);
}

// addFbm's lanes (the lattice values and the sums along y, eight at a time where the CPU has
// AVX-512) give the one-by-one values to the bit: tiles whose texels are finer than the
// lattice and coarser (octaves finer than a texel, box-averaged), of sizes that are and are
// not multiples of eight, anisotropic too.
TEST(MaterialNoise, FbmInLanesIsTheOneByOneFbm) {
  FbmParams p;
  p.wavelength_m = 0.05;
  p.octaves = 6;
  p.amplitude = 0.7;
  for (double aspect : {1.0, 0.4}) {
    p.aspect = aspect;
    for (double texel : {2e-4, 3e-3, 2e-2}) {
      for (int n : {8, 13, 36, 132}) {
        const TileRequest req{-0.37, 1.9, texel, n};
        std::vector<float> lanes(static_cast<std::size_t>(n) * n, 0.25f), each = lanes;
        addFbm(req, p, 11, 3, lanes.data());
        addFbm(req, p, 11, 3, each.data(), false);
        ASSERT_EQ(lanes, each) << "texel " << texel << " n " << n << " aspect " << aspect;
        EXPECT_GT(stddev(each), 1e-3);
      }
    }
  }
}

TEST(MaterialShapes, CircleRectAreaMatchesClosedForms) {
  const double pi = std::acos(-1.0);
  EXPECT_NEAR(circleRectArea(-2, 2, -2, 2, 1.0), pi, 1e-12);           // whole disc
  EXPECT_NEAR(circleRectArea(0, 2, 0, 2, 1.0), pi / 4.0, 1e-12);       // a quadrant
  EXPECT_NEAR(circleRectArea(-0.5, 0.5, -0.5, 0.5, 1.0), 1.0, 1e-12);  // inside
  // Disc of radius 1 in the half plane x > 0.5: r^2 acos(d) - d sqrt(1 - d^2).
  EXPECT_NEAR(circleRectArea(0.5, 2, -2, 2, 1.0), std::acos(0.5) - 0.5 * std::sqrt(0.75), 1e-12);
  Shape s;
  s.a = 0.01;
  s.b = 0.004;
  s.cos_t = std::cos(0.3);
  s.sin_t = std::sin(0.3);
  // Coverage summed over a fine grid gives the ellipse's area.
  const double t = 0.001;
  double sum = 0.0;
  for (int j = -20; j < 20; ++j) {
    for (int i = -20; i < 20; ++i) sum += shapeCoverage(s, (i + 0.5) * t, (j + 0.5) * t, t);
  }
  EXPECT_NEAR(sum * t * t, pi * s.a * s.b, 0.01 * pi * s.a * s.b);
}

// Given circles in one cell of a source: the drawing of one layer of them.
class FixedCircles final : public ShapeSource {
 public:
  explicit FixedCircles(std::vector<Shape> shapes) : shapes_(std::move(shapes)) {}
  double cellX() const override { return 1.0; }
  double cellY() const override { return 1.0; }
  double reach() const override { return 0.1; }
  void generate(std::int64_t ci, std::int64_t cj, std::vector<Shape>& out) const override {
    if (ci == 0 && cj == 0) out.insert(out.end(), shapes_.begin(), shapes_.end());
  }
  double minObjectHeight() const override { return 0.0; }
  double maxObjectHeight() const override { return 0.0; }
  double smallestDetail() const override { return 0.001; }

 private:
  std::vector<Shape> shapes_;
};

TEST(MaterialShapes, DrawnTileIsEveryTexelsCoverageComposited) {
  // Rotated ellipses 2-30 texels long (at angles that include 0 and 90 degrees, where a row's
  // range of texels comes from one slab only) and some partly outside the tile, drawn by
  // drawShapeLayer, against every texel of the tile composited by shapeCoverage directly:
  // the texels the drawing skips must be those whose coverage is 0, so the tile is the same to
  // the bit.
  const double t = 0.004, pi = std::acos(-1.0);
  const int n = 48;
  std::vector<Shape> shapes;
  std::uint64_t state = 12345;
  auto uniform = [&state]() {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0);
  };
  const double angles[] = {0.0, pi / 2, pi, -pi / 2, 1e-12, pi / 2 + 1e-12};
  for (int k = 0; k < 60; ++k) {
    Shape s;
    s.cx = -0.02 + uniform() * (n * t + 0.04);
    s.cy = -0.02 + uniform() * (n * t + 0.04);
    s.a = t * (1.0 + 14.0 * uniform());  // never inside one texel (drawn by its area there)
    s.b = s.a * (0.1 + 0.9 * uniform());
    const double theta = k < 6 ? angles[k] : 2.0 * pi * uniform();
    s.cos_t = std::cos(theta);
    s.sin_t = std::sin(theta);
    s.albedo = static_cast<float>(0.1 + 0.8 * uniform());
    s.height = static_cast<float>(0.01 * uniform());
    s.key = uniform();
    s.id = static_cast<std::uint64_t>(k);
    shapes.push_back(s);
  }
  const FixedCircles source(shapes);
  LayerStats none;  // density 0: drawn exactly
  const std::size_t count = static_cast<std::size_t>(n) * n;
  std::vector<float> albedo(count, 0.3f), height(count, 0.0f);
  drawShapeLayer({0.0, 0.0, t, n}, source, none, albedo.data(), height.data());

  std::vector<Shape> order = shapes;
  // (The drawing's compositing order: by key, then id.)
  std::sort(order.begin(), order.end(),
            [](const Shape& p, const Shape& q) { return p.key != q.key ? p.key < q.key : p.id < q.id; });
  int covered = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      float a = 0.3f, h = 0.0f;
      for (const Shape& s : order) {
        const double c = shapeCoverage(s, (i + 0.5) * t, (j + 0.5) * t, t);
        if (c <= 0.0) continue;
        const auto fc = static_cast<float>(c);
        a = a * (1.0f - fc) + fc * s.albedo;
        h = h * (1.0f - fc) + fc * s.height;
      }
      covered += a != 0.3f;
      const std::size_t k = static_cast<std::size_t>(j) * n + i;
      ASSERT_EQ(albedo[k], a) << i << " " << j;
      ASSERT_EQ(height[k], h) << i << " " << j;
    }
  EXPECT_GT(covered, static_cast<int>(count) / 4);  // the shapes do cover much of the tile
}

TEST(MaterialShapes, ShapesCoverTexelsByTheirAreaInsideOneTexelOrAcrossSeveral) {
  // Texels of 10 mm from the origin; white circles drawn over black ground.
  const double t = 0.01, pi = std::acos(-1.0);
  const int n = 8;
  auto circle = [](double cx, double cy, double r, std::uint64_t id) {
    Shape s;
    s.cx = cx;
    s.cy = cy;
    s.a = s.b = r;
    s.albedo = 1.0f;
    s.key = static_cast<double>(id);
    s.id = id;
    return s;
  };
  // One inside texel (2, 5), off its centre; one across the corner of texels (5..6, 1..2).
  const Shape inside = circle(0.0262, 0.0538, 0.0015, 1), across = circle(0.0603, 0.0198, 0.002, 2);
  const FixedCircles source({inside, across});
  LayerStats none;  // density 0: drawn exactly, no mean field
  std::vector<float> albedo(static_cast<std::size_t>(n) * n, 0.0f), height(albedo.size(), 0.0f);
  drawShapeLayer({0.0, 0.0, t, n}, source, none, albedo.data(), height.data());
  auto at = [&](int i, int j) { return static_cast<double>(albedo[static_cast<std::size_t>(j) * n + i]); };
  const double area_in = pi * inside.a * inside.a / (t * t), area_across = pi * across.a * across.a / (t * t);
  EXPECT_NEAR(at(2, 5), area_in, 1e-6);
  // The circle across four texels covers each by its part, which add up to its area.
  double sum_across = 0.0, sum_rest = 0.0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (i >= 5 && i <= 6 && j >= 1 && j <= 2) {
        EXPECT_GT(at(i, j), 0.0) << i << " " << j;
        sum_across += at(i, j);
      } else if (!(i == 2 && j == 5)) {
        sum_rest += at(i, j);
      }
    }
  EXPECT_NEAR(sum_across, area_across, 1e-6);
  EXPECT_EQ(sum_rest, 0.0);
  // The same circle as the inside one, drawn by the per-texel coverage (shapeCoverage) over its
  // texel, gives the same value.
  EXPECT_NEAR(shapeCoverage(inside, 0.025, 0.055, t), area_in, 1e-12);
}

TEST(MaterialBounds, HeightsAndAlbedoWithinBounds) {
  for (const std::string& base : materialNames()) {
    for (const std::string& name : {base, base + "_uneven"}) {
      SCOPED_TRACE(name);
      const MaterialPtr m = makeMaterial(name, 9);
      for (const double t : {workingTexel(*m), 0.004, 0.02, 0.1}) {
        const Tile tile = fill(*m, -0.2, -0.1, t, 40);
        for (std::size_t k = 0; k < tile.albedo.size(); ++k) {
          ASSERT_TRUE(std::isfinite(tile.albedo[k]) && std::isfinite(tile.height[k]));
          ASSERT_GE(tile.albedo[k], 0.0f);
          ASSERT_LE(tile.albedo[k], 1.0f);
          ASSERT_GE(static_cast<double>(tile.height[k]), m->minHeight()) << "t=" << t;
          ASSERT_LE(static_cast<double>(tile.height[k]), m->maxHeight()) << "t=" << t;
        }
      }
    }
  }
}

TEST(MaterialTapeFloor, SquaresSitOnTheFifteenCentimetreGrid) {
  const MaterialPtr m = makeMaterial("tape_floor", 4);
  TapeFloorParams p;
  const double g = p.grid_m, t = 0.001;
  for (const auto& [k, l] : std::vector<std::pair<int, int>>{{0, 0}, {3, -2}, {-7, 5}, {40, 11}}) {
    SCOPED_TRACE(::testing::Message() << "mark " << k << "," << l);
    const double cx = k * g, cy = l * g;
    const int n = 60;  // 6 cm around the node
    const Tile tile = fill(*m, cx - 0.5 * n * t, cy - 0.5 * n * t, t, n);
    EXPECT_LT(tile.a(n / 2, n / 2), 0.15);            // the mark's centre
    EXPECT_LT(tile.a(n / 2 + 10, n / 2 - 10), 0.15);  // 1 cm off: still on the tape
    EXPECT_GT(tile.a(n / 2 + 16, n / 2), 0.4);        // 1.6 cm off: floor
    EXPECT_GT(tile.a(n / 2, n / 2 - 17), 0.4);
    EXPECT_GT(tile.h(n / 2, n / 2), 1e-4);  // tape thickness
  }
  // One grid period: the dark fraction is the tape's share of the area.
  const Tile period = fill(*m, -0.5 * g, -0.5 * g, g / 254.0, 254);
  int dark = 0;
  for (float a : period.albedo) dark += a < 0.3f;
  const double expected = std::pow(p.tape_size_m / g, 2.0);
  EXPECT_NEAR(dark / (254.0 * 254.0), expected, 0.15 * expected);
  // High contrast marks on a light floor.
  EXPECT_GT(*std::max_element(period.albedo.begin(), period.albedo.end()) -
                *std::min_element(period.albedo.begin(), period.albedo.end()),
            0.4f);
  EXPECT_GT(mean(period.albedo), 0.45);
}

TEST(MaterialStatistics, ContrastIsInAPlausibleRange) {
  struct Range {
    double std_lo, std_hi, mean_lo, mean_hi;
  };
  const std::map<std::string, Range> ranges = {
      {"concrete", {0.005, 0.05, 0.25, 0.5}}, {"sand", {0.005, 0.05, 0.35, 0.6}},
      {"gravel", {0.08, 0.25, 0.15, 0.5}},    {"soil", {0.01, 0.1, 0.08, 0.3}},
      {"grass", {0.04, 0.15, 0.1, 0.3}},      {"lathe_dots", {0.15, 0.4, 0.4, 0.75}},
      {"sugar_beet", {0.03, 0.2, 0.1, 0.35}}, {"weeds", {0.01, 0.15, 0.08, 0.3}}};
  for (const auto& [name, r] : ranges) {
    SCOPED_TRACE(name);
    const MaterialPtr m = makeMaterial(name, 2);
    const Tile tile = fill(*m, 0.0, 0.0, 0.002, 256);  // 0.5 m square
    const double s = stddev(tile.albedo), mu = mean(tile.albedo);
    EXPECT_GT(s, r.std_lo);
    EXPECT_LT(s, r.std_hi);
    EXPECT_GT(mu, r.mean_lo);
    EXPECT_LT(mu, r.mean_hi);
  }
}

TEST(MaterialSugarBeet, LeavesAreThreeToEightCentimetresAboveTheSoil) {
  FieldParams f;
  f.sugar_beet = true;
  f.soil.max_clod_height_m = 0.012;
  // Leaves are told apart by albedo below: keep bright soil stones out of the patch.
  f.soil.stones_per_m2 = 0.0;
  const MaterialPtr m = makeField(f, 17);
  EXPECT_EQ(m->name(), "sugar_beet");
  EXPECT_LE(m->maxHeight(), f.beet.max_leaf_height_m + 2e-6);
  // A 0.5 m x 0.4 m patch: one row (x = 0.25) and two plant positions.
  const double t = 0.002;
  const Tile tile = fill(*m, 0.0, 0.0, t, 250);
  int leaf = 0, leaf_in_band = 0, high = 0;
  for (std::size_t k = 0; k < tile.albedo.size(); ++k) {
    const float h = tile.height[k];
    if (h > 0.02f) ++high;
    if (static_cast<double>(tile.albedo[k]) >= f.beet.min_leaf_albedo * 0.97) {  // on a leaf
      ++leaf;
      const double hd = h;
      if (hd >= f.beet.min_leaf_height_m - 1e-4 && hd <= f.beet.max_leaf_height_m + 1e-4) {
        ++leaf_in_band;
      }
    }
  }
  EXPECT_GT(leaf, 500) << "no plants";
  EXPECT_GT(leaf_in_band, 0.97 * leaf);
  EXPECT_GT(high, 500);
  // Rows: leaves only near the row line x = 0.25 (+- one leaf and a half).
  for (int j = 0; j < 250; ++j) {
    for (int i = 0; i < 250; ++i) {
      const double x = (i + 0.5) * t;
      if (std::abs(x - f.beet.row_offset_m) > 0.13) {
        EXPECT_LT(tile.h(i, j), 0.02f) << x;
      }
    }
  }
}

TEST(MaterialFeatures, GravelStonesSoilClodsAndGrassHeights) {
  const Tile gravel = fill(*makeMaterial("gravel", 1), 0.0, 0.0, 5e-4, 200);
  const float gmax = *std::max_element(gravel.height.begin(), gravel.height.end());
  EXPECT_GT(gmax, 0.002f);  // stone domes of a few mm
  EXPECT_LT(gmax, 0.0061f);
  const Tile soil = fill(*makeMaterial("soil", 1), 0.0, 0.0, 0.002, 250);
  const auto [smin, smax] = std::minmax_element(soil.height.begin(), soil.height.end());
  EXPECT_GT(*smax - *smin, 0.01f);  // clods: 1-3 cm of relief
  EXPECT_LT(*smax - *smin, 0.05f);
  const Tile grass = fill(*makeMaterial("grass", 1), 0.0, 0.0, 0.001, 200);
  std::vector<float> h = grass.height;
  std::nth_element(h.begin(), h.begin() + h.size() / 2, h.end());
  EXPECT_GT(h[h.size() / 2], 0.015f);  // most of the ground is covered by 2-5 cm blades
  EXPECT_LE(*std::max_element(grass.height.begin(), grass.height.end()), 0.05f + 1e-6f);
}

TEST(MaterialRelief, UnevenBoxSlopeBlocksAndBounds) {
  FieldParams f;
  const MaterialPtr soil = makeField(f, 3);
  UnevenBoxParams u;
  const MaterialPtr uneven = makeRelief(soil, unevenBoxRelief(u, 3), 3);
  const Tile base = fill(*soil, u.x0, u.y0, 0.005, 140);
  const Tile tile = fill(*uneven, u.x0, u.y0, 0.005, 140);  // 0.7 m along y
  double lo = 1.0, hi = -1.0;
  for (int j = 0; j < 140; ++j) {
    for (int i = 0; i < 60; ++i) {  // 0.3 m across
      const double r = tile.h(i, j) - base.h(i, j);
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
  }
  EXPECT_NEAR(hi - lo, u.peak_to_peak_m, 0.1 * u.peak_to_peak_m);
  EXPECT_LT(lo, -0.5 * u.peak_to_peak_m);  // mostly holes
  EXPECT_GE(uneven->maxHeight() - uneven->minHeight(), hi - lo);

  ReliefParams r;
  r.ramp_gradient_y = 0.1;
  r.ramp_y0 = 0.0;
  r.ramp_y1 = 0.2;
  r.blocks.push_back({0.1, 0.1, 0.2, 0.15, 0.03});
  r.bumps.push_back({-0.2, 0.1, 0.03, -0.02, false});
  const MaterialPtr flat = makeLatheDots({}, 1);
  const MaterialPtr track = makeRelief(flat, r, 1);
  EXPECT_NEAR(track->maxHeight(), 0.1 * 0.2 + 0.03, 1e-5);
  EXPECT_NEAR(track->minHeight(), -0.02, 1e-5);
  const Tile ramp = fill(*track, 0.0, 0.0, 0.01, 30);
  EXPECT_NEAR(ramp.h(0, 5), 0.1 * 0.055, 1e-6);           // on the ramp (y = 0.055)
  EXPECT_NEAR(ramp.h(0, 25), 0.02, 1e-6);                 // past its top
  EXPECT_NEAR(ramp.h(15, 12), 0.1 * 0.125 + 0.03, 1e-6);  // on the block
  EXPECT_NEAR(ramp.h(10, 12), 0.1 * 0.125 + 0.03, 1e-6);  // the block's first texel
  const Tile edge = fill(*track, 0.1 - 0.0005, 0.125 - 0.0005, 0.001, 1);
  EXPECT_NEAR(edge.h(0, 0), 0.1 * 0.125 + 0.015, 1e-6);  // straddles the edge x = 0.1: half
  const Tile hole = fill(*track, -0.2 - 0.0005, 0.1 - 0.0005, 0.001, 1);
  EXPECT_NEAR(hole.h(0, 0), 0.1 * 0.1 - 0.02, 1e-5);
}

TEST(MaterialThreads, ConcurrentFillsEqualSerialOnes) {
  const MaterialPtr m = makeMaterial("sugar_beet_weeds", 8);
  const int tiles = 8;
  std::vector<Tile> serial, parallel(tiles);
  for (int k = 0; k < tiles; ++k) serial.push_back(fill(*m, 0.1 * k, -0.05 * k, 0.002, 64));
  std::vector<std::thread> threads;
  for (int k = 0; k < tiles; ++k) {
    threads.emplace_back([&, k] { parallel[k] = fill(*m, 0.1 * k, -0.05 * k, 0.002, 64); });
  }
  for (std::thread& th : threads) th.join();
  for (int k = 0; k < tiles; ++k) {
    EXPECT_EQ(serial[k].albedo, parallel[k].albedo);
    EXPECT_EQ(serial[k].height, parallel[k].height);
  }
}

TEST(MaterialParams, InvalidParametersThrow) {
  TapeFloorParams tape;
  tape.tape_size_m = 0.2;  // larger than the grid
  EXPECT_THROW(makeTapeFloor(tape, 1), InvalidArgument);
  LatheDotsParams dots;
  dots.max_dot_radius_m = 0.01;
  EXPECT_THROW(makeLatheDots(dots, 1), InvalidArgument);
  UnevenBoxParams box;
  box.x1 = box.x0;
  EXPECT_THROW(unevenBoxRelief(box, 1), InvalidArgument);
}

}  // namespace
}  // namespace agrivo::sim
