// setUpRaysLanes and shadeHitsLanes (ground_row_packets.h) eight rays at a time, in 8-vectors of doubles (one
// AVX-512 register each), on x86-64 CPUs with AVX-512F, DQ and VL: each lane does the four
// lanes' operations (ground_row_packets.cpp), which are renderGroundRow's, in their order, so
// the same directions, footprints, lights, points and mip levels to the bit. Fused multiply-adds are off here, as in
// the other AVX-512 files, so that each product is rounded as in the four lanes.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/ground_row_packets.h"

namespace agrivo::sim {

#if defined(__x86_64__)

// Compiled for AVX-512 and called only where the CPU has it (Terrain::Sampler::
// eightLanesAvailable); the vectors stay inside this file, and no inline function of the
// sampler, Eigen or the standard library is called here (the sampler's constants come as
// arguments): an out-of-line copy compiled for AVX-512 could be the one the linker keeps for
// the whole program.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2,avx512f,avx512dq,avx512vl")
#pragma GCC optimize("fp-contract=off")

}  // namespace agrivo::sim

#include <immintrin.h>

#include "agrivo/sim/packet_math.h"
#include "agrivo/sim/packet_math8.h"

namespace agrivo::sim {
namespace {

// Eight triples of doubles as three 8-vectors (two fours, as loadTriples).
inline void loadTriples8(const double* p, D8* a, D8* b, D8* c) {
  D4 a0, b0, c0, a1, b1, c1;
  loadTriples(p, &a0, &b0, &c0);
  loadTriples(p + 12, &a1, &b1, &c1);
  *a = joinHalves(a0, a1);
  *b = joinHalves(b0, b1);
  *c = joinHalves(c0, c1);
}

}  // namespace

int setUpRaysLanes8(const GroundRowLanes& row, const Eigen::Vector3f* r, const double* angle, int n,
                    Eigen::Vector3d* dirs, double* footprint_angle, double* t1) {
  using V = Lanes<8>;
  const double* m = row.r;
  const D8 r00 = V::splat(m[0]), r01 = V::splat(m[1]), r02 = V::splat(m[2]), r10 = V::splat(m[3]),
           r11 = V::splat(m[4]), r12 = V::splat(m[5]), r20 = V::splat(m[6]), r21 = V::splat(m[7]),
           r22 = V::splat(m[8]);
  const D8 floor_dz = V::splat(1e-3), descends = V::splat(-1e-12), max_range = V::splat(row.max_range),
           none = V::splat(-1.0);
  // (The vectors' memory directly: no Eigen function is compiled here, see above.)
  const float* rays = reinterpret_cast<const float*>(r);
  double* out = reinterpret_cast<double*>(dirs);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    D4 rx0, ry0, rz0, rx1, ry1, rz1;
    loadTriples(rays + 3 * i, &rx0, &ry0, &rz0);
    loadTriples(rays + 3 * i + 12, &rx1, &ry1, &rz1);
    const D8 rx = joinHalves(rx0, rx1), ry = joinHalves(ry0, ry1), rz = joinHalves(rz0, rz1);
    const D8 dx = (r00 * rx + r01 * ry) + r02 * rz;
    const D8 dy = (r10 * rx + r11 * ry) + r12 * rz;
    const D8 dz = r20 * rx + (r21 * ry + r22 * rz);
    storeTriples(out + 3 * i, half(dx, 0), half(dy, 0), half(dz, 0));
    storeTriples(out + 3 * i + 12, half(dx, 1), half(dy, 1), half(dz, 1));
    D8 ang;
    std::memcpy(&ang, angle + i, sizeof ang);
    const D8 down = -dz;
    // std::max(-d.z, 1e-3); the square root rounds as std::sqrt does.
    const D8 fa = ang / V::sqrt(down < floor_dz ? floor_dz : down);
    const D8 te = dz < descends ? max_range : none;
    std::memcpy(footprint_angle + i, &fa, sizeof fa);
    std::memcpy(t1 + i, &te, sizeof te);
  }
  return i;
}

int shadeHitsLanes8(const GroundRowLanes& row, const Terrain::Sampler::SurfaceHit* g, const Eigen::Vector3d* dirs,
                    const double* angle, int n, double inv_texel0_d, double max_level, int levels, int* hit,
                    double* irr, double* px, double* py, Terrain::Sampler::Lod* lods, int* hits_out) {
  using V = Lanes<8>;
  typedef std::int32_t J8i __attribute__((vector_size(32)));
  const D8 zero = V::splat(0.0), one = V::splat(1.0), max_range = V::splat(row.max_range), floor_cos = V::splat(1e-3);
  const D8 ox = V::splat(row.o[0]), oy = V::splat(row.o[1]);
  const D8 sx = V::splat(row.to_sun[0]), sy = V::splat(row.to_sun[1]), sz = V::splat(row.to_sun[2]);
  const D8 ambient = V::splat(row.ambient), sun = V::splat(row.sun);
  const D8 inv_texel0 = V::splat(inv_texel0_d);
  const F8 min_blend = F8{} + 1e-3f;
  const J8i last_level = J8i{} + levels;
  const double* d3 = reinterpret_cast<const double*>(dirs);
  int m = 0;
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    D8 t, gx, gy, dx, dy, dz;
    loadTriples8(&g[i].t, &t, &gx, &gy);
    loadTriples8(d3 + 3 * i, &dx, &dy, &dz);
    const int met = V::movemask((t > zero) & (t < max_range));
    if (met == 0) {
      for (int k = 0; k < 8; ++k) hit[i + k] = -1;
      continue;
    }
    // unitNormal (renderer.cpp): one square root and one division.
    const D8 inv_len = one / V::sqrt((gx * gx + gy * gy) + one);
    const D8 nx = -gx * inv_len, ny = -gy * inv_len, nz = inv_len;
    const D8 lit = ambient + sun * vmax(zero, (nx * sx + ny * sy) + nz * sz);
    const D8 cos_d = vabs((nx * dx + ny * dy) + nz * dz);
    D8 ang;
    std::memcpy(&ang, angle + i, sizeof ang);
    const D8 footprint = (t * ang) / V::sqrt(cos_d < floor_cos ? floor_cos : cos_d);
    const D8 qx = ox + t * dx, qy = oy + t * dy;
    // lodFor lane by lane: levelFor, its level (the truncation), blend (rounded to float) and
    // whether the next level is blended in, the same operations.
    const D8 l = levelsFor(footprint * inv_texel0, max_level);
    const J8i level = __builtin_convertvector(l, J8i);
    const F8 blend = __builtin_convertvector(l - __builtin_convertvector(level, D8), F8);
    const J8i two = ~((blend < min_blend) | (level + 1 >= last_level));
    storeShaded<8>(met, lit, level, blend, two, qx, qy, hit + i, irr + i, lods, px, py, &m);
  }
  *hits_out = m;
  return i;
}

#pragma GCC pop_options

#else  // not x86-64

int setUpRaysLanes8(const GroundRowLanes&, const Eigen::Vector3f*, const double*, int, Eigen::Vector3d*, double*,
                    double*) {
  return 0;
}

int shadeHitsLanes8(const GroundRowLanes&, const Terrain::Sampler::SurfaceHit*, const Eigen::Vector3d*, const double*,
                    int, double, double, int, int*, double*, double*, double*, Terrain::Sampler::Lod*, int* hits_out) {
  *hits_out = 0;
  return 0;
}

#endif

}  // namespace agrivo::sim
