#include "agrivo/sim/material_shapes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "agrivo/core/check.h"

namespace agrivo::sim {
namespace {

// Half chord of the circle of radius r at height h >= 0.
double halfChord(double h, double r) { return h < r ? std::sqrt(r * r - h * h) : 0.0; }

// Indefinite integral of sqrt(r^2 - x^2) - h.
double segmentIntegral(double x, double h, double r) {
  const double q = std::clamp(x / r, -1.0, 1.0);
  return 0.5 * (std::sqrt(std::max(0.0, 1.0 - q * q)) * x * r + r * r * std::asin(q) - 2.0 * h * x);
}

// Area of the disc above the line y = h (h >= 0) between x0 <= x1.
double areaAbove(double x0, double x1, double h, double r) {
  const double s = halfChord(h, r);
  // [x0, x1] beside the chord [-s, s]: both ends clamp to one of its ends, and the two
  // integrals are the same value (0 exactly, without their square roots and arcsines).
  if (x0 >= s || x1 <= -s) return 0.0;
  return segmentIntegral(std::clamp(x1, -s, s), h, r) -
         segmentIntegral(std::clamp(x0, -s, s), h, r);
}

}  // namespace

double circleRectArea(double x0, double x1, double y0, double y1, double r) {
  if (x0 > x1) std::swap(x0, x1);
  if (y0 > y1) std::swap(y0, y1);
  if (y0 < 0.0) {
    if (y1 < 0.0) return circleRectArea(x0, x1, -y1, -y0, r);
    // Both halves of a rectangle across y = 0, each above that line after reflection
    // (the area above y = 0 computed once for both: the same value).
    const double above_axis = areaAbove(x0, x1, 0.0, r);
    return (above_axis - areaAbove(x0, x1, -y0, r)) + (above_axis - areaAbove(x0, x1, y1, r));
  }
  return areaAbove(x0, x1, y0, r) - areaAbove(x0, x1, y1, r);
}

double shapeCoverage(const Shape& s, double px, double py, double t) {
  const double h = 0.5 * t;
  const double dx = px - s.cx;
  const double dy = py - s.cy;
  if (s.rect) {
    const double ox = std::min(dx + h, s.a) - std::max(dx - h, -s.a);
    if (ox <= 0.0) return 0.0;
    const double oy = std::min(dy + h, s.b) - std::max(dy - h, -s.b);
    if (oy <= 0.0) return 0.0;
    return std::min(1.0, ox * oy / (t * t));
  }
  const double u = dx * s.cos_t + dy * s.sin_t;
  const double v = -dx * s.sin_t + dy * s.cos_t;
  const double au = std::abs(u);
  const double av = std::abs(v);
  if (au - h >= s.a || av - h >= s.b) return 0.0;
  const double fu = (au + h) / s.a;
  const double fv = (av + h) / s.b;
  if (fu * fu + fv * fv <= 1.0) return 1.0;  // the whole square is inside
  const double k = s.a / s.b;                // scale v so that the ellipse is a circle of r = a
  const double area = circleRectArea(u - h, u + h, (v - h) * k, (v + h) * k, s.a) / k;
  return std::clamp(area / (t * t), 0.0, 1.0);
}

namespace {

void applyMeanField(int count, const LayerStats& st, float* albedo, float* height) {
  const float ag = static_cast<float>(st.albedo_gain), ao = static_cast<float>(st.albedo_offset);
  const float hg = static_cast<float>(st.height_gain), ho = static_cast<float>(st.height_offset);
  for (int k = 0; k < count; ++k) {
    albedo[k] = ag * albedo[k] + ao;
    height[k] = hg * height[k] + ho;
  }
}

void drawExact(const TileRequest& req, const ShapeSource& source, float* albedo, float* height) {
  const int n = req.n;
  const double t = req.texel_m;
  const double margin = source.reach() + t;
  const double x_lo = req.x0 - margin, x_hi = req.x0 + n * t + margin;
  const double y_lo = req.y0 - margin, y_hi = req.y0 + n * t + margin;
  const auto ci0 = static_cast<std::int64_t>(std::floor(x_lo / source.cellX()));
  const auto ci1 = static_cast<std::int64_t>(std::floor(x_hi / source.cellX()));
  const auto cj0 = static_cast<std::int64_t>(std::floor(y_lo / source.cellY()));
  const auto cj1 = static_cast<std::int64_t>(std::floor(y_hi / source.cellY()));
  // The shapes and their drawing order in buffers that each thread keeps from tile to tile: a
  // far-field tile holds tens of thousands of grains, and fresh buffers of that size cost more
  // in page faults than their filling (one buffer of each per thread, at its largest tile's size).
  thread_local std::vector<Shape> shapes;
  shapes.clear();
  for (std::int64_t cj = cj0; cj <= cj1; ++cj) {
    for (std::int64_t ci = ci0; ci <= ci1; ++ci) source.generate(ci, cj, shapes);
  }
  // Each object's texel range in the tile; those outside it (most of the margin's) are
  // dropped before the objects are put in their compositing order.
  const double diag = 0.70710678118654752 * t;  // the rotated texel square reaches this far
  // single: the shape lies inside the one texel (i0, j0), whose coverage is then its area
  // (see below).
  struct Drawn {
    double key;
    std::uint64_t id;
    int shape, i0, i1, j0, j1;
    bool single;
  };
  thread_local std::vector<Drawn> drawn;
  drawn.clear();
  drawn.reserve(shapes.size());
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    const Shape& s = shapes[k];
    // The shape's own half extents along x and y, then those of the texels it can reach.
    double sx, sy, ex, ey;
    if (s.rect) {
      sx = s.a;
      sy = s.b;
      ex = s.a + 0.5 * t;
      ey = s.b + 0.5 * t;
    } else {
      sx = std::sqrt(s.a * s.a * s.cos_t * s.cos_t + s.b * s.b * s.sin_t * s.sin_t);
      sy = std::sqrt(s.a * s.a * s.sin_t * s.sin_t + s.b * s.b * s.cos_t * s.cos_t);
      ex = sx + diag;
      ey = sy + diag;
    }
    // A shape inside one texel square (texel i spans [x0 + i t, x0 + (i + 1) t]) covers that
    // texel by its area and no other: one update instead of a coverage integral over each
    // texel of its range. Far-field tiles hold tens of thousands of grains smaller than a
    // texel.
    const double fx0 = std::floor((s.cx - sx - req.x0) / t), fy0 = std::floor((s.cy - sy - req.y0) / t);
    if (fx0 == std::floor((s.cx + sx - req.x0) / t) && fy0 == std::floor((s.cy + sy - req.y0) / t)) {
      if (fx0 < 0.0 || fx0 >= n || fy0 < 0.0 || fy0 >= n) continue;  // in the margin
      const int i = static_cast<int>(fx0), j = static_cast<int>(fy0);
      drawn.push_back({s.key, s.id, static_cast<int>(k), i, i, j, j, true});
      continue;
    }
    const int i0 = std::max(0, static_cast<int>(std::floor((s.cx - ex - req.x0) / t - 0.5)));
    const int i1 = std::min(n - 1, static_cast<int>(std::ceil((s.cx + ex - req.x0) / t - 0.5)));
    const int j0 = std::max(0, static_cast<int>(std::floor((s.cy - ey - req.y0) / t - 0.5)));
    const int j1 = std::min(n - 1, static_cast<int>(std::ceil((s.cy + ey - req.y0) / t - 0.5)));
    if (i0 > i1 || j0 > j1) continue;
    drawn.push_back({s.key, s.id, static_cast<int>(k), i0, i1, j0, j1, false});
  }
  std::sort(drawn.begin(), drawn.end(), [](const Drawn& p, const Drawn& q) {
    return p.key != q.key ? p.key < q.key : p.id < q.id;
  });
  for (const Drawn& dr : drawn) {
    const Shape& s = shapes[static_cast<std::size_t>(dr.shape)];
    const int i0 = dr.i0, i1 = dr.i1, j0 = dr.j0, j1 = dr.j1;
    // An ellipse's texels in a row: shapeCoverage is 0 where the texel centre lies outside
    // the rotated rectangle |u| < a + h, |v| < b + h (h half a texel), which in a row is an
    // interval of x. The texels whose centres lie in it, widened by a thousandth of a texel
    // on each side (far more than the rounding of either computation), are looked at; the
    // others would give 0 and are skipped, so the tile is the same.
    const bool ellipse_rows = !dr.single && !s.rect;
    const double reach_u = s.a + 0.5 * t, reach_v = s.b + 0.5 * t;
    for (int j = j0; j <= j1; ++j) {
      const double py = req.y0 + (j + 0.5) * t;
      int row_i0 = i0, row_i1 = i1;
      if (ellipse_rows) {
        const double dy = py - s.cy;
        double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
        // |dx cos + dy sin| < reach_u and |-dx sin + dy cos| < reach_v, each a slab in dx.
        auto slab = [&](double gain, double offset, double reach) {
          if (std::abs(gain) < 1e-9) return;
          const double e0 = (-reach - offset) / gain, e1 = (reach - offset) / gain;
          lo = std::max(lo, std::min(e0, e1));
          hi = std::min(hi, std::max(e0, e1));
        };
        slab(s.cos_t, dy * s.sin_t, reach_u);
        slab(-s.sin_t, dy * s.cos_t, reach_v);
        if (!(lo <= hi)) continue;
        // Texel i's centre is x0 + (i + 0.5) t.
        const double first = std::ceil((s.cx + lo - req.x0) / t - 0.5 - 1e-3);
        const double last = std::floor((s.cx + hi - req.x0) / t - 0.5 + 1e-3);
        row_i0 = static_cast<int>(std::clamp(first, static_cast<double>(i0), static_cast<double>(i1) + 1.0));
        row_i1 = static_cast<int>(std::clamp(last, static_cast<double>(i0) - 1.0, static_cast<double>(i1)));
      }
      for (int i = row_i0; i <= row_i1; ++i) {
        const double px = req.x0 + (i + 0.5) * t;
        const double c = dr.single ? std::min(1.0, (s.rect ? 4.0 : std::numbers::pi) * s.a * s.b / (t * t))
                                   : shapeCoverage(s, px, py, t);
        if (c <= 0.0) continue;
        double rho2 = 0.0;
        if (s.dome != 0.0f || s.shade != 0.0f) {
          const double dx = px - s.cx, dy = py - s.cy;
          const double u = (dx * s.cos_t + dy * s.sin_t) / s.a;
          const double v = (-dx * s.sin_t + dy * s.cos_t) / s.b;
          rho2 = std::min(1.0, u * u + v * v);
        }
        const std::size_t k = static_cast<std::size_t>(j) * n + i;
        const float fc = static_cast<float>(c);
        const float shade = static_cast<float>(1.0 - static_cast<double>(s.shade) * rho2);
        const float a = s.multiply ? albedo[k] * s.albedo * shade : s.albedo * shade;
        const float h = s.height + s.dome * static_cast<float>(1.0 - rho2);
        albedo[k] = albedo[k] * (1.0f - fc) + fc * a;
        height[k] = height[k] * (1.0f - fc) + fc * h;
      }
    }
  }
}

}  // namespace

LayerStats estimateLayerStats(const ShapeSource& source, int cells) {
  LayerStats st;
  // Density from the objects of cells x cells cells.
  std::vector<Shape> shapes;
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) source.generate(i, j, shapes);
  }
  const double area = static_cast<double>(cells) * cells * source.cellX() * source.cellY();
  st.density = static_cast<double>(shapes.size()) / area;
  // Effect: draw a square patch over grounds (A, H) = (0, 0) and (1, 1).
  const int n = 192;
  const double side = cells * std::max(source.cellX(), source.cellY());
  const TileRequest req{0.0, 0.0, side / n, n};
  const std::size_t count = static_cast<std::size_t>(n) * n;
  std::vector<float> a0(count, 0.0f), h0(count, 0.0f), a1(count, 1.0f), h1(count, 1.0f);
  drawExact(req, source, a0.data(), h0.data());
  drawExact(req, source, a1.data(), h1.data());
  double sa0 = 0.0, sa1 = 0.0, sh0 = 0.0, sh1 = 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    sa0 += static_cast<double>(a0[k]);
    sa1 += static_cast<double>(a1[k]);
    sh0 += static_cast<double>(h0[k]);
    sh1 += static_cast<double>(h1[k]);
  }
  const double inv = 1.0 / static_cast<double>(count);
  st.albedo_offset = sa0 * inv;
  st.albedo_gain = (sa1 - sa0) * inv;
  st.height_offset = sh0 * inv;
  st.height_gain = (sh1 - sh0) * inv;
  return st;
}

void drawShapeLayer(const TileRequest& req, const ShapeSource& source, const LayerStats& stats,
                    float* albedo, float* height) {
  AGRIVO_CHECK(req.n > 0 && req.texel_m > 0.0, "invalid TileRequest");
  const int count = req.n * req.n;
  const double per_texel = stats.density * req.texel_m * req.texel_m;
  const double w =
      std::clamp((per_texel - kMeanFieldStart) / (kMeanFieldEnd - kMeanFieldStart), 0.0, 1.0);
  if (w >= 1.0) {
    applyMeanField(count, stats, albedo, height);
    return;
  }
  if (w <= 0.0) {
    drawExact(req, source, albedo, height);
    return;
  }
  std::vector<float> ma(albedo, albedo + count), mh(height, height + count);
  applyMeanField(count, stats, ma.data(), mh.data());
  drawExact(req, source, albedo, height);
  const float fw = static_cast<float>(w);
  for (int k = 0; k < count; ++k) {
    albedo[k] += fw * (ma[static_cast<std::size_t>(k)] - albedo[k]);
    height[k] += fw * (mh[static_cast<std::size_t>(k)] - height[k]);
  }
}

}  // namespace agrivo::sim
