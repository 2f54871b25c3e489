#include "agrivo/sim/material_noise.h"

#include <algorithm>
#include <cmath>

#include "agrivo/core/check.h"

namespace agrivo::sim {
namespace {

// Integral of K(u) = 1 - 3u^2 + 2|u|^3 from -1 to u (0 below -1, 1 above 1).
double kernelIntegral(double u) {
  if (u <= -1.0) return 0.0;
  if (u >= 1.0) return 1.0;
  const double a = std::abs(u);
  const double part = a - a * a * a + 0.5 * a * a * a * a;
  return u >= 0.0 ? 0.5 + part : 0.5 - part;
}

double kernel(double u) {
  const double a = std::abs(u);
  return a >= 1.0 ? 0.0 : 1.0 - 3.0 * a * a + 2.0 * a * a * a;
}

// The lattice weights of one texel along one axis: lattice indices first..first+count-1.
struct AxisWeights {
  std::int64_t first = 0;
  int count = 0;
  double w[16] = {};
};

// Texel [c - h, c + h] in lattice units (h = half width in lattice units).
AxisWeights axisWeights(double c, double h) {
  AxisWeights aw;
  const double lo = c - h;
  const double hi = c + h;
  // Lattice point i contributes when the kernel support (i - 1, i + 1) meets [lo, hi].
  aw.first = static_cast<std::int64_t>(std::floor(lo - 1.0)) + 1;
  const std::int64_t last = static_cast<std::int64_t>(std::ceil(hi + 1.0)) - 1;
  aw.count = static_cast<int>(std::min<std::int64_t>(last - aw.first + 1, 16));
  const double width = hi - lo;
  for (int k = 0; k < aw.count; ++k) {
    const double i = static_cast<double>(aw.first + k);
    if (width < 1e-6) {
      aw.w[k] = kernel(c - i);  // a point sample: the limit of the box average
    } else {
      aw.w[k] = (kernelIntegral(hi - i) - kernelIntegral(lo - i)) / width;
    }
  }
  return aw;
}

}  // namespace

double FbmParams::bound() const {
  double sum = 0.0;
  double a = std::abs(amplitude);
  for (int k = 0; k < octaves; ++k) {
    sum += a;
    a *= std::abs(gain);
  }
  return sum;
}

double FbmParams::finestWavelength() const {
  const double finest = wavelength_m / std::pow(lacunarity, std::max(0, octaves - 1));
  return finest * std::min(1.0, aspect);
}

bool FbmParams::valid() const {
  return wavelength_m > 0.0 && octaves >= 0 && octaves <= 24 && lacunarity > 1.0 && aspect > 0.0 &&
         std::isfinite(amplitude) && std::isfinite(gain);
}

namespace {

void latticeRowEach(std::uint64_t seed, std::int64_t a0, std::int64_t b, int count, float* out) {
  for (int a = 0; a < count; ++a) out[a] = static_cast<float>(2.0 * hashToUnit(hash2(seed, a0 + a, b)) - 1.0);
}

#if defined(__x86_64__)

bool noiseLanesAvailable() {
  static const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  return avx512;
}

// Compiled for AVX-512 (F and DQ: vpmullq, vcvtuqq2pd) and called only where the CPU has it.
// hash2, mix64 and hashToUnit written out in the lanes, not called: an out-of-line copy of an
// inline function compiled here could be the one the linker keeps for the whole program. The
// integer steps are exact, the conversion of h >> 11 (below 2^53) to double too, 2 u is exact,
// so 2 u - 1 and its rounding to float are the scalar code's.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2,avx512f,avx512dq,avx512vl")
#pragma GCC optimize("fp-contract=off")

typedef std::uint64_t U8 __attribute__((vector_size(64)));
typedef double D8 __attribute__((vector_size(64)));
typedef float F8 __attribute__((vector_size(32)));

inline U8 mixLanes(U8 z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The first count - count % 8 values; returns how many it did.
int latticeRowLanes(std::uint64_t seed, std::int64_t a0, std::int64_t b, int count, float* out) {
  // mix64(b + 0x632be59bd9b4e019), the same for the whole row.
  const U8 zb = mixLanes(U8{} + (static_cast<std::uint64_t>(b) + 0x632be59bd9b4e019ULL));
  const U8 lane = {0, 1, 2, 3, 4, 5, 6, 7};
  int a = 0;
  for (; a + 8 <= count; a += 8) {
    const U8 ua = (static_cast<std::uint64_t>(a0) + static_cast<std::uint64_t>(a)) + lane;
    const U8 h = mixLanes(seed ^ mixLanes((ua * 0xd6e8feb86659fd93ULL) ^ zb));
    const D8 u = __builtin_convertvector(h >> 11, D8) * (1.0 / 9007199254740992.0);
    const F8 v = __builtin_convertvector(2.0 * u - 1.0, F8);
    __builtin_memcpy(out + a, &v, sizeof v);
  }
  return a;
}

// One texel row of an octave, eight texels at a time: row[i] += amp * float(sum_q w[q] h_q[i]),
// h_q the lattice row sums from `rows` on (n doubles each), the sum from 0 in q's order with
// each product rounded, as the one-by-one loop adds it up. Returns how many texels it did.
int columnSumsLanesAvx512(const double* rows, int n, const double* w, int count, float amp, float* row) {
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    D8 acc = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    for (int q = 0; q < count; ++q) {
      D8 h;
      __builtin_memcpy(&h, rows + static_cast<std::ptrdiff_t>(q) * n + i, sizeof h);
      acc = acc + w[q] * h;
    }
    F8 r;
    __builtin_memcpy(&r, row + i, sizeof r);
    r = r + amp * __builtin_convertvector(acc, F8);
    __builtin_memcpy(row + i, &r, sizeof r);
  }
  return i;
}

#pragma GCC pop_options
#pragma GCC diagnostic pop

int columnSumsLanes(const double* rows, int n, const double* w, int count, float amp, float* row) {
  return noiseLanesAvailable() ? columnSumsLanesAvx512(rows, n, w, count, amp, row) : 0;
}

#else

bool noiseLanesAvailable() { return false; }
int latticeRowLanes(std::uint64_t, std::int64_t, std::int64_t, int, float*) { return 0; }
int columnSumsLanes(const double*, int, const double*, int, float, float*) { return 0; }

#endif

}  // namespace

void latticeRow(std::uint64_t seed, std::int64_t a0, std::int64_t b, int count, float* out, bool lanes) {
  const int done = lanes && noiseLanesAvailable() ? latticeRowLanes(seed, a0, b, count, out) : 0;
  latticeRowEach(seed, a0 + done, b, count - done, out + done);
}

void addFbm(const TileRequest& req, const FbmParams& params, std::uint64_t seed,
            std::uint64_t stream, float* out, bool lanes) {
  AGRIVO_CHECK(params.valid(), "invalid FbmParams");
  AGRIVO_CHECK(req.n > 0 && req.texel_m > 0.0, "invalid TileRequest");
  const int n = req.n;
  double lx = params.wavelength_m;
  double amp = params.amplitude;
  // Work buffers that each thread keeps from call to call, grown but never shrunk: an octave
  // finer than the texel caches up to (4 n)^2 lattice values, and buffers of that size made
  // afresh for every tile cost more in page faults and zero-filling than their use. Every
  // element read below is written first.
  thread_local std::vector<AxisWeights> wx, wy;
  thread_local std::vector<float> grid;
  thread_local std::vector<double> rows, acc;
  auto atLeast = [](auto& v, std::size_t size) {
    if (v.size() < size) v.resize(size);
  };
  atLeast(wx, static_cast<std::size_t>(n));
  atLeast(wy, static_cast<std::size_t>(n));
  for (int oct = 0; oct < params.octaves; ++oct, lx /= params.lacunarity, amp *= params.gain) {
    const double ly = lx * params.aspect;
    if (std::min(lx, ly) < kFbmDropRatio * req.texel_m) break;  // finer octaves only shrink
    const std::uint64_t oseed = mix64(seed ^ mix64(stream * 131 + static_cast<std::uint64_t>(oct)));
    // A per-octave lattice offset (in lattice units) so octaves do not share grid lines.
    const double offx = hashToUnit(mix64(oseed + 1)) * 1000.0;
    const double offy = hashToUnit(mix64(oseed + 2)) * 1000.0;
    const double hx = 0.5 * req.texel_m / lx;
    const double hy = 0.5 * req.texel_m / ly;
    for (int i = 0; i < n; ++i) {
      wx[static_cast<std::size_t>(i)] =
          axisWeights((req.x0 + (i + 0.5) * req.texel_m) / lx + offx, hx);
    }
    for (int j = 0; j < n; ++j) {
      wy[static_cast<std::size_t>(j)] =
          axisWeights((req.y0 + (j + 0.5) * req.texel_m) / ly + offy, hy);
    }
    // Cache the lattice values the tile touches.
    const std::int64_t gx0 = wx.front().first;
    const std::int64_t gy0 = wy.front().first;
    const AxisWeights& wx_last = wx[static_cast<std::size_t>(n - 1)];
    const AxisWeights& wy_last = wy[static_cast<std::size_t>(n - 1)];
    const std::int64_t gnx = wx_last.first + wx_last.count - gx0;
    const std::int64_t gny = wy_last.first + wy_last.count - gy0;
    atLeast(grid, static_cast<std::size_t>(gnx * gny));
    for (std::int64_t b = 0; b < gny; ++b)
      latticeRow(oseed, gx0, gy0 + b, static_cast<int>(gnx), grid.data() + b * gnx, lanes);
    // The box-filtered value is separable: sum_q wy[q] * (sum_p wx[p] * g[q][p]). The inner
    // sums, one per lattice row and texel column, are shared by all the tile's rows (the same
    // operations in the same order as summing per texel, so the same values to the bit).
    atLeast(rows, static_cast<std::size_t>(gny) * static_cast<std::size_t>(n));
    for (std::int64_t b = 0; b < gny; ++b) {
      const float* g = grid.data() + b * gnx;
      double* h = rows.data() + b * n;
      for (int i = 0; i < n; ++i) {
        const AxisWeights& ax = wx[static_cast<std::size_t>(i)];
        const float* gi = g + (ax.first - gx0);
        double s = 0.0;
        for (int p = 0; p < ax.count; ++p) s += ax.w[p] * static_cast<double>(gi[p]);
        h[i] = s;
      }
    }
    const float famp = static_cast<float>(amp);
    atLeast(acc, static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
      const AxisWeights& ay = wy[static_cast<std::size_t>(j)];
      float* row = out + static_cast<std::ptrdiff_t>(j) * n;
      const int done = !lanes ? 0 : columnSumsLanes(rows.data() + (ay.first - gy0) * n, n, ay.w, ay.count, famp, row);
      if (done == n) continue;
      std::fill(acc.begin(), acc.begin() + n, 0.0);
      for (int q = 0; q < ay.count; ++q) {
        const double w = ay.w[q];
        const double* h = rows.data() + (ay.first + q - gy0) * n;
        for (int i = done; i < n; ++i) acc[static_cast<std::size_t>(i)] += w * h[i];
      }
      for (int i = done; i < n; ++i) row[i] += famp * static_cast<float>(acc[static_cast<std::size_t>(i)]);
    }
  }
}

std::vector<float> fbmTile(const TileRequest& req, const FbmParams& params, std::uint64_t seed,
                           std::uint64_t stream) {
  std::vector<float> out(static_cast<std::size_t>(req.n) * static_cast<std::size_t>(req.n), 0.0f);
  addFbm(req, params, seed, stream, out.data());
  return out;
}

}  // namespace agrivo::sim
