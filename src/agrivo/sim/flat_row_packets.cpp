// renderFlatRowLanes (flat_row_packets.h): a flat row's pixels, the four sub-samples of each in
// the lanes of 4-vectors of doubles (AVX2). Each lane does the operations of renderFlatRow's
// pairs (renderer.cpp) in their order: the ray turned into the world, its range to the plane,
// the test that it meets the plane within range, the point it meets it at; then the pixel's mip
// levels from its first sub-sample, as renderFlatRow takes them, its four albedos
// (Terrain::Sampler::albedosEach, for many pixels at a time) and their sum, lit, in the same order. So the same values to the
// bit.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/flat_row_packets.h"

namespace agrivo::sim {

#if defined(__x86_64__)

// Compiled for AVX2 and called only where the CPU has it; the vectors stay inside this file,
// so the ABI GCC warns about (AVX vectors without AVX) is not used. Of the sampler it calls
// lodFor (inlined) and albedosEach (compiled for every CPU, elsewhere).
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2")

}  // namespace agrivo::sim

#include "agrivo/sim/packet_math.h"

namespace agrivo::sim {
static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "a Vector3f is its three floats");

int renderFlatRowLanes(const FlatRowLanes& row, Terrain::Sampler& sampler, float* dst, int* left) {
  if (!Terrain::Sampler::packetMarchAvailable()) return -1;
  const D4 r00 = splat(row.r[0]), r01 = splat(row.r[1]), r02 = splat(row.r[2]), r10 = splat(row.r[3]),
           r11 = splat(row.r[4]), r12 = splat(row.r[5]), r20 = splat(row.r[6]), r21 = splat(row.r[7]),
           r22 = splat(row.r[8]);
  const D4 ox = splat(row.ox), oy = splat(row.oy), dz0 = splat(row.dz0);
  const D4 descends = splat(-1e-12), zero = splat(0.0), max_range = splat(row.max_range);
  const double irradiance = row.irradiance, inv_n = row.inv_n;
  int n_left = 0;
  // In chunks of pixels: first the ground points and mip levels of those whose four rays meet
  // the plane, then their lookups together, then their sums.
  constexpr int kChunk = 64;
  double px[4 * kChunk], py[4 * kChunk];
  Terrain::Sampler::Lod lods[4 * kChunk];
  float albedo[4 * kChunk];
  int column[kChunk];
  for (int u0 = 0; u0 < row.width; u0 += kChunk) {
    const int u1 = u0 + kChunk < row.width ? u0 + kChunk : row.width;
    int m = 0;
    for (int u = u0; u < u1; ++u) {
      D4 rx, ry, rz;  // the pixel's four rays
      loadTriples(reinterpret_cast<const float*>(row.rays + 4 * static_cast<std::size_t>(u)), &rx, &ry, &rz);
      const D4 dz = r20 * rx + r21 * ry + r22 * rz;
      const D4 t = dz0 / dz;
      // (A ray outside the lens model has NaN components: no hit.)
      const I4 hit = (dz < descends) & (t > zero) & (t <= max_range);
      if (movemask(hit) != 0xF) {
        left[n_left++] = u;
        continue;
      }
      const D4 gx = ox + t * ((r00 * rx + r01 * ry) + r02 * rz);
      const D4 gy = oy + t * ((r10 * rx + r11 * ry) + r12 * rz);
      std::memcpy(px + 4 * m, &gx, sizeof gx);
      std::memcpy(py + 4 * m, &gy, sizeof gy);
      // The pixel's mip levels from its first sub-sample (renderFlatRow: std::max(-dz, 1e-3)).
      const double dz_first = dz[0];
      const Terrain::Sampler::Lod lod =
          sampler.lodFor(t[0] * static_cast<double>(row.angles[u]) / std::sqrt(-dz_first < 1e-3 ? 1e-3 : -dz_first));
      for (int k = 0; k < 4; ++k) lods[4 * m + k] = lod;
      column[m++] = u;
    }
    sampler.albedosEach(px, py, lods, 4 * m, albedo);
    for (int i = 0; i < m; ++i) {
      double sum = 0.0;
      for (int k = 0; k < 4; ++k) sum += static_cast<double>(albedo[4 * i + k]) * irradiance;
      dst[column[i]] = static_cast<float>(sum * inv_n);
    }
  }
  return n_left;
}

#pragma GCC pop_options

#else  // not x86-64: every pixel one by one

int renderFlatRowLanes(const FlatRowLanes&, Terrain::Sampler&, float*, int*) { return -1; }

#endif

}  // namespace agrivo::sim
