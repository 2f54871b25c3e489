// Large-scale relief as a layer over any material.
//   ramp:   gx clamp(x, x0, x1) + gy clamp(y, y0, y1)   (texel average exact)
//   bumps:  Gaussian A exp(-r^2 / (2 sigma^2))          (texel average exact, erf)
//           raised cosine A (1 + cos(pi r / R)) / 2     (point sample; R >> texel)
//   blocks: axis-aligned steps                          (texel coverage exact)
//   random: one raised-cosine bump inside each jittered cell, amplitude in [-a, a]
//           (bumps never overlap, so the bound is a)

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"
#include "agrivo/sim/material_library.h"

namespace agrivo::sim {
namespace {

// Integral of clamp(v, a, b) from a to u.
double clampIntegral(double u, double a, double b) {
  if (u <= a) return a * (u - a);
  if (u <= b) return 0.5 * (u * u - a * a);
  return 0.5 * (b * b - a * a) + b * (u - b);
}

// Box average of clamp(v, a, b) over [c - h, c + h].
double clampAverage(double c, double h, double a, double b) {
  if (h < 1e-12) return std::clamp(c, a, b);
  return (clampIntegral(c + h, a, b) - clampIntegral(c - h, a, b)) / (2.0 * h);
}

// Box average of exp(-d^2 / (2 s^2)) over d in [c - h, c + h].
double gaussAverage(double c, double h, double s) {
  if (h < 1e-6 * s) return std::exp(-0.5 * c * c / (s * s));
  const double k = 1.0 / (std::sqrt(2.0) * s);
  return s * std::sqrt(0.5 * std::numbers::pi) * (std::erf((c + h) * k) - std::erf((c - h) * k)) /
         (2.0 * h);
}

double cosineBump(double r, double radius) {
  return r >= radius ? 0.0 : 0.5 * (1.0 + std::cos(std::numbers::pi * r / radius));
}

class ReliefMaterial final : public Material {
 public:
  ReliefMaterial(MaterialPtr base, ReliefParams p, std::uint64_t seed, std::string name)
      : base_(std::move(base)), p_(std::move(p)), seed_(seed), name_(std::move(name)) {
    AGRIVO_CHECK(base_ != nullptr, "makeRelief: null base material");
    if (p_.ramp_x1 < p_.ramp_x0 || p_.ramp_y1 < p_.ramp_y0) {
      throw InvalidArgument("ReliefParams: ramp ranges must have x0 <= x1, y0 <= y1");
    }
    for (const Bump& b : p_.bumps) {
      if (!(b.radius_m > 0.0)) throw InvalidArgument("ReliefParams: bump radius must be > 0");
    }
    if (p_.random_bump_spacing_m < 0.0) {
      throw InvalidArgument("ReliefParams: random_bump_spacing_m must be >= 0");
    }
    const double rx0 = p_.ramp_gradient_x * p_.ramp_x0, rx1 = p_.ramp_gradient_x * p_.ramp_x1;
    const double ry0 = p_.ramp_gradient_y * p_.ramp_y0, ry1 = p_.ramp_gradient_y * p_.ramp_y1;
    double lo = std::min(rx0, rx1) + std::min(ry0, ry1);
    double hi = std::max(rx0, rx1) + std::max(ry0, ry1);
    for (const Bump& b : p_.bumps) (b.amplitude_m < 0.0 ? lo : hi) += b.amplitude_m;
    for (const Block& b : p_.blocks) (b.height_m < 0.0 ? lo : hi) += b.height_m;
    if (p_.random_bump_spacing_m > 0.0) {
      lo -= std::abs(p_.random_bump_amplitude_m);
      hi += std::abs(p_.random_bump_amplitude_m);
    }
    relief_lo_ = lo;
    relief_hi_ = hi;
  }

  std::string name() const override { return name_; }
  double finestTexel() const override { return base_->finestTexel(); }
  double minHeight() const override { return base_->minHeight() + relief_lo_ - kHeightBoundMargin; }
  double maxHeight() const override { return base_->maxHeight() + relief_hi_ + kHeightBoundMargin; }

  void fillTile(const TileRequest& req, float* albedo, float* height) const override {
    base_->fillTile(req, albedo, height);
    const double t = req.texel_m, h = 0.5 * t;
    for (int j = 0; j < req.n; ++j) {
      const double y = req.y0 + (j + 0.5) * t;
      for (int i = 0; i < req.n; ++i) {
        const double x = req.x0 + (i + 0.5) * t;
        const double r = relief(x, y, h);
        const std::size_t k = static_cast<std::size_t>(j) * req.n + i;
        height[k] += static_cast<float>(r);
        if (p_.albedo_per_m != 0.0) {
          const double f = std::max(0.0, 1.0 + p_.albedo_per_m * r);
          albedo[k] = static_cast<float>(std::clamp(static_cast<double>(albedo[k]) * f, 0.0, 1.0));
        }
      }
    }
  }

 private:
  // Texel average of the relief at centre (x, y), half width h.
  double relief(double x, double y, double h) const {
    double r = p_.ramp_gradient_x * clampAverage(x, h, p_.ramp_x0, p_.ramp_x1) +
               p_.ramp_gradient_y * clampAverage(y, h, p_.ramp_y0, p_.ramp_y1);
    for (const Bump& b : p_.bumps) {
      if (b.cosine) {
        r += b.amplitude_m * cosineBump(std::hypot(x - b.x, y - b.y), b.radius_m);
      } else {
        r += b.amplitude_m * gaussAverage(x - b.x, h, b.radius_m) *
             gaussAverage(y - b.y, h, b.radius_m);
      }
    }
    for (const Block& b : p_.blocks) {
      const double ox = std::min(x + h, b.x1) - std::max(x - h, b.x0);
      const double oy = std::min(y + h, b.y1) - std::max(y - h, b.y0);
      if (ox > 0.0 && oy > 0.0) r += b.height_m * std::min(1.0, ox * oy / (4.0 * h * h));
    }
    if (p_.random_bump_spacing_m > 0.0) {
      const double s = p_.random_bump_spacing_m;
      const auto ci = static_cast<std::int64_t>(std::floor(x / s));
      const auto cj = static_cast<std::int64_t>(std::floor(y / s));
      CellRng rng(hash2(mix64(seed_ ^ 0x7e11efULL), ci, cj));
      const double radius = s * rng.uniform(0.2, 0.5);
      const double cx = (static_cast<double>(ci) + rng.uniform(radius / s, 1.0 - radius / s)) * s;
      const double cy = (static_cast<double>(cj) + rng.uniform(radius / s, 1.0 - radius / s)) * s;
      const double amp = p_.random_bump_amplitude_m * rng.uniform(-1.0, 1.0);
      r += amp * cosineBump(std::hypot(x - cx, y - cy), radius);
    }
    return r;
  }

  MaterialPtr base_;
  ReliefParams p_;
  std::uint64_t seed_;
  std::string name_;
  double relief_lo_ = 0.0, relief_hi_ = 0.0;
};

}  // namespace

MaterialPtr makeRelief(MaterialPtr base, const ReliefParams& params, std::uint64_t seed,
                       const std::string& name) {
  AGRIVO_CHECK(base != nullptr, "makeRelief: null base material");
  std::string n = name.empty() ? base->name() + "_relief" : name;
  return std::make_shared<ReliefMaterial>(std::move(base), params, seed, std::move(n));
}

bool UnevenBoxParams::Check(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  for (const double v : {x0, y0, x1, y1, peak_to_peak_m, min_radius_m, max_radius_m, mound_fraction, albedo_per_m})
    if (!std::isfinite(v)) return fail("every value must be finite");
  if (!(x1 > x0 && y1 > y0)) return fail("the box is empty (x1_m must exceed x0_m, and y1_m y0_m)");
  if (holes < 0 || holes > kMaxHoles) return fail("holes must be in [0, " + std::to_string(kMaxHoles) + "]");
  if (!(min_radius_m > 0.0 && max_radius_m >= min_radius_m))
    return fail("the radii must satisfy 0 < min_radius_m <= max_radius_m");
  if (!(peak_to_peak_m >= 0.0)) return fail("peak_to_peak_m must be >= 0");
  return true;
}

ReliefParams unevenBoxRelief(const UnevenBoxParams& p, std::uint64_t seed) {
  std::string why;
  if (!p.Check(&why)) throw InvalidArgument("UnevenBoxParams: " + why);
  ReliefParams r;
  r.albedo_per_m = p.albedo_per_m;
  CellRng rng(mix64(seed ^ 0xb0c5ULL));
  const double w = p.x1 - p.x0, l = p.y1 - p.y0;
  for (int k = 0; k < p.holes; ++k) {
    Bump b;
    b.radius_m = rng.uniform(p.min_radius_m, p.max_radius_m);
    // Spread the holes along the box (its long axis, y): one per stretch of l / holes.
    b.x = p.x0 + w * rng.uniform(0.3, 0.7);
    b.y = p.y0 + l * (k + rng.uniform(0.3, 0.7)) / p.holes;
    b.amplitude_m = -(k == 0 ? 1.0 : rng.uniform(0.5, 1.0));
    r.bumps.push_back(b);
  }
  if (p.mound_fraction > 0.0 && p.holes > 0) {
    Bump m;
    m.radius_m = p.min_radius_m;
    m.x = p.x0 + w * rng.uniform(0.2, 0.8);
    m.y = p.y0 + l * rng.uniform(0.1, 0.9);
    m.amplitude_m = p.mound_fraction;
    r.bumps.push_back(m);
  }
  // Scale so that the peak-to-peak relief measured over the box equals peak_to_peak_m.
  double lo = 0.0, hi = 0.0;
  const int steps = 80;
  for (int j = 0; j <= steps; ++j) {
    for (int i = 0; i <= steps; ++i) {
      const double x = p.x0 + w * i / steps, y = p.y0 + l * j / steps;
      double v = 0.0;
      for (const Bump& b : r.bumps) {
        const double dx = x - b.x, dy = y - b.y;
        v += b.amplitude_m * std::exp(-0.5 * (dx * dx + dy * dy) / (b.radius_m * b.radius_m));
      }
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  const double scale = hi - lo > 0.0 ? p.peak_to_peak_m / (hi - lo) : 0.0;
  for (Bump& b : r.bumps) b.amplitude_m *= scale;
  return r;
}

}  // namespace agrivo::sim
