#include "agrivo/sim/analytic_material.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace agrivo::sim {
namespace {
double sinc(double x) { return std::fabs(x) < 1e-9 ? 1.0 : std::sin(x) / x; }
}  // namespace

AnalyticMaterialParams AnalyticMaterialParams::randomTexture(std::uint64_t seed, int count,
                                                             double min_wavelength_m,
                                                             double max_wavelength_m, double contrast) {
  AnalyticMaterialParams p;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double lmin = std::log(min_wavelength_m), lmax = std::log(max_wavelength_m);
  double total = 0.0;
  for (int i = 0; i < count; ++i) {
    const double lambda = std::exp(lmin + (lmax - lmin) * uni(rng));
    const double dir = 2.0 * M_PI * uni(rng);
    PlaneWave w;
    w.k = (2.0 * M_PI / lambda) * Eigen::Vector2d(std::cos(dir), std::sin(dir));
    w.amplitude = std::sqrt(lambda);  // more energy at larger scales, like natural images
    w.phase = 2.0 * M_PI * uni(rng);
    total += w.amplitude;
    p.albedo_waves.push_back(w);
  }
  for (auto& w : p.albedo_waves) w.amplitude *= contrast / total * 2.0;
  return p;
}

AnalyticMaterial::AnalyticMaterial(AnalyticMaterialParams params) : params_(std::move(params)) {
  for (const auto& w : params_.height_waves) height_bound_ += std::fabs(w.amplitude);
}

double AnalyticMaterial::albedoAt(double x, double y) const {
  double a = params_.mean_albedo;
  for (const auto& w : params_.albedo_waves) a += w.amplitude * std::sin(w.k.x() * x + w.k.y() * y + w.phase);
  return std::clamp(a, 0.0, 1.0);
}

double AnalyticMaterial::heightAt(double x, double y) const {
  double h = 0.0;
  for (const auto& w : params_.height_waves) h += w.amplitude * std::sin(w.k.x() * x + w.k.y() * y + w.phase);
  return h;
}

void AnalyticMaterial::fillTile(const TileRequest& req, float* albedo, float* height) const {
  const double s = req.texel_m;
  // Box average over [x - s/2, x + s/2] x [y - s/2, y + s/2] of sin(kx x + ky y + p) is
  // sin(kx x + ky y + p) * sinc(kx s / 2) * sinc(ky s / 2).
  struct W {
    double kx, ky, a, p;
  };
  auto filtered = [s](const std::vector<PlaneWave>& waves) {
    std::vector<W> out;
    for (const auto& w : waves)
      out.push_back({w.k.x(), w.k.y(), w.amplitude * sinc(w.k.x() * s / 2) * sinc(w.k.y() * s / 2), w.phase});
    return out;
  };
  const std::vector<W> aw = filtered(params_.albedo_waves), hw = filtered(params_.height_waves);
  // Along a row, sin(phi0 + i * delta) by rotating (cos, sin) by delta each texel: two
  // multiply-adds per wave and texel instead of a sin (re-seeded every row, so the error
  // stays at the 1e-13 level over a tile).
  std::vector<double> acc_a(static_cast<std::size_t>(req.n)), acc_h(static_cast<std::size_t>(req.n));
  auto accumulate = [&](const std::vector<W>& waves, double y, std::vector<double>& acc) {
    for (const W& w : waves) {
      const double phi0 = w.kx * (req.x0 + 0.5 * s) + w.ky * y + w.p;
      const double cd = std::cos(w.kx * s), sd = std::sin(w.kx * s);
      double c = std::cos(phi0), sn = std::sin(phi0);
      for (int i = 0; i < req.n; ++i) {
        acc[static_cast<std::size_t>(i)] += w.a * sn;
        const double c2 = c * cd - sn * sd;
        sn = sn * cd + c * sd;
        c = c2;
      }
    }
  };
  for (int j = 0; j < req.n; ++j) {
    const double y = req.y0 + (j + 0.5) * s;
    std::fill(acc_a.begin(), acc_a.end(), params_.mean_albedo);
    std::fill(acc_h.begin(), acc_h.end(), 0.0);
    accumulate(aw, y, acc_a);
    accumulate(hw, y, acc_h);
    for (int i = 0; i < req.n; ++i) {
      albedo[j * req.n + i] = static_cast<float>(std::clamp(acc_a[static_cast<std::size_t>(i)], 0.0, 1.0));
      height[j * req.n + i] = static_cast<float>(acc_h[static_cast<std::size_t>(i)]);
    }
  }
}

}  // namespace agrivo::sim
