#include "agrivo/sim/analytic_material.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <type_traits>
#include <utility>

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
  // Two rows (j, j + 1) at a time, one in each lane of a 2-vector (GCC's generic vectors: SSE2
  // on x86-64, NEON on arm64): both rows step a wave by the same rotation, so each lane does
  // exactly the operations of one row by itself, and one instruction serves two texels.
  typedef double Double2 __attribute__((vector_size(16)));
  std::vector<Double2> acc_a(static_cast<std::size_t>(req.n)), acc_h(static_cast<std::size_t>(req.n));
  // The rotation by delta of each wave, the same for every row.
  auto steps = [s](const std::vector<W>& waves) {
    std::vector<std::pair<double, double>> out;
    for (const W& w : waves) out.emplace_back(std::cos(w.kx * s), std::sin(w.kx * s));
    return out;
  };
  const std::vector<std::pair<double, double>> a_steps = steps(aw), h_steps = steps(hw);
  // Up to kGroup waves walk a row pair together: their rotations are independent chains that
  // overlap, where one wave at a time waits on each step of its own. Each texel still adds
  // the waves in their order, so the sums are the same to the bit.
  constexpr int kGroup = 4;
  auto accumulate = [&](const std::vector<W>& waves, const std::vector<std::pair<double, double>>& step,
                        const double y[2], std::vector<Double2>& acc) {
    for (std::size_t w0 = 0; w0 < waves.size(); w0 += kGroup) {
      const int m = static_cast<int>(std::min<std::size_t>(kGroup, waves.size() - w0));
      Double2 c[kGroup] = {}, sn[kGroup] = {};
      double amp[kGroup] = {}, cd[kGroup] = {}, sd[kGroup] = {};
      for (int g = 0; g < m; ++g) {
        const W& w = waves[w0 + static_cast<std::size_t>(g)];
        for (int r = 0; r < 2; ++r) {
          const double phi0 = w.kx * (req.x0 + 0.5 * s) + w.ky * y[r] + w.p;
          c[g][r] = std::cos(phi0);
          sn[g][r] = std::sin(phi0);
        }
        amp[g] = w.a;
        cd[g] = step[w0 + static_cast<std::size_t>(g)].first;
        sd[g] = step[w0 + static_cast<std::size_t>(g)].second;
      }
      auto walk = [&](auto group) {
        constexpr int M = decltype(group)::value;
        for (int i = 0; i < req.n; ++i) {
          Double2& a = acc[static_cast<std::size_t>(i)];
          for (int g = 0; g < M; ++g) {
            a += amp[g] * sn[g];
            const Double2 c2 = c[g] * cd[g] - sn[g] * sd[g];
            sn[g] = sn[g] * cd[g] + c[g] * sd[g];
            c[g] = c2;
          }
        }
      };
      switch (m) {
        case 4: walk(std::integral_constant<int, 4>()); break;
        case 3: walk(std::integral_constant<int, 3>()); break;
        case 2: walk(std::integral_constant<int, 2>()); break;
        default: walk(std::integral_constant<int, 1>()); break;
      }
    }
  };
  for (int j = 0; j < req.n; j += 2) {
    // An odd last row is computed in both lanes and written once.
    const int j1 = std::min(j + 1, req.n - 1);
    const double y[2] = {req.y0 + (j + 0.5) * s, req.y0 + (j1 + 0.5) * s};
    const Double2 mean = {params_.mean_albedo, params_.mean_albedo};
    std::fill(acc_a.begin(), acc_a.end(), mean);
    std::fill(acc_h.begin(), acc_h.end(), Double2{0.0, 0.0});
    accumulate(aw, a_steps, y, acc_a);
    accumulate(hw, h_steps, y, acc_h);
    const int rows[2] = {j, j1};
    for (int r = 0; r < (j1 > j ? 2 : 1); ++r)
      for (int i = 0; i < req.n; ++i) {
        const int k = rows[r] * req.n + i;
        albedo[k] = static_cast<float>(std::clamp(acc_a[static_cast<std::size_t>(i)][r], 0.0, 1.0));
        height[k] = static_cast<float>(acc_h[static_cast<std::size_t>(i)][r]);
      }
  }
}

}  // namespace agrivo::sim
