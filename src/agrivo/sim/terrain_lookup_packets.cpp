// The four-point trilinear albedo lookups of Terrain::Sampler::albedos4 (see terrain.h): the
// four sub-samples of each pixel over flat ground, in the lanes of vector operations (AVX2, on
// x86-64 CPUs that have it). Each lane does albedos()'s operations in the same order on the same
// values (its texel by the same shift by 2^31, its fractions rounded to float, the bilinear
// pair and the blend in float, no fused multiply-add), so the same values to the bit. Where a
// pixel's four points do not all lie in the tile of the last lookup, or its level is another,
// albedos() does them one by one (and takes the tile they end in as the current one).

#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

#if defined(__x86_64__)

// Compiled for AVX2 and called only where the CPU has it (packetMarchAvailable); the vectors
// stay inside this file, so the ABI GCC warns about (AVX vectors without AVX) is not used.
// It calls no inline function of the sampler or the standard library but the vector's
// element access (inlined): an out-of-line copy compiled for AVX2 could be the one the linker
// keeps for the whole program.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2")

}  // namespace agrivo::sim

#include "agrivo/sim/packet_math.h"

namespace agrivo::sim {

namespace {

typedef float F8 __attribute__((vector_size(32)));
typedef std::int32_t J8 __attribute__((vector_size(32)));
typedef double D2 __attribute__((vector_size(16)));

inline D2 load2(const double* p) {
  D2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline F4 load4(const float* p) {
  F4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
// {lo, hi} as one vector of twice the lanes (vinsertf128).
inline D4 join(D2 lo, D2 hi) { return __builtin_ia32_vinsertf128_pd256(__builtin_ia32_pd256_pd(lo), hi, 1); }
inline F8 join(F4 lo, F4 hi) { return __builtin_ia32_vinsertf128_ps256(__builtin_ia32_ps256_ps(lo), hi, 1); }

}  // namespace

int Terrain::Sampler::albedos4Lanes(const double* x, const double* y, const Lod* lods, int groups, float* out) {
  const int n = terrain_.options_.tile_texels;
  const int stride = 2 * (n + 1);  // floats from texel column i to i + 1 (pairs)
  const D4 offset = splat(2147483648.0), half = splat(0.5), zero = splat(0.0), size = splat(static_cast<double>(n));
  // The current tile (cursor_), and where its first texel lies as the shifted texel
  // coordinates below count it (exact in doubles).
  const int level = cursor_.level;
  const float* data = cursor_.data;
  if (data == nullptr) return 0;
  const D4 inv = splat(inv_texel_[static_cast<std::size_t>(level)]);
  const D4 first_x = splat(2147483648.0 + static_cast<double>(cursor_.origin_x));
  const D4 first_y = splat(2147483648.0 + static_cast<double>(cursor_.origin_y));
  int g = 0;
  for (; g < groups; ++g, x += 4, y += 4, out += 4) {
    const Lod& lod = lods[g];
    if (lod.level != level) break;
    // (In halves: callers store their points two at a time, and a load of the whole from two
    // stores would wait for both to reach the cache.)
    const D4 px = join(load2(x), load2(x + 2)), py = join(load2(y), load2(y + 2));
    // splitTexel lane by lane: g + 2^31, its floor (the truncation of a positive number) and
    // the fraction; the texel relative to the current tile's first, exact in doubles.
    const D4 sx = (px * inv - half) + offset, sy = (py * inv - half) + offset;
    const D4 fl_x = floorv(sx), fl_y = floorv(sy);
    const D4 lx = fl_x - first_x, ly = fl_y - first_y;
    const I4 inside = (lx >= zero) & (lx < size) & (ly >= zero) & (ly < size);
    if (movemask(inside) != 0xF) break;
    const D4 fx = sx - fl_x, fy = sy - fl_y;
    const J4 li = __builtin_convertvector(lx, J4), lj = __builtin_convertvector(ly, J4);
    const J4 off = li * stride + 2 * lj;
    // Lane l's two columns of pairs, {(i, j), (i, j + 1)} and {(i + 1, j), (i + 1, j + 1)}, as
    // bilinearPair reads them; lanes 0 and 1 in the halves of one 8-vector, 2 and 3 in another.
    const F8 r0_01 = join(load4(data + off[0]), load4(data + off[1]));
    const F8 r1_01 = join(load4(data + off[0] + stride), load4(data + off[1] + stride));
    const F8 r0_23 = join(load4(data + off[2]), load4(data + off[3]));
    const F8 r1_23 = join(load4(data + off[2] + stride), load4(data + off[3] + stride));
    const F4 a = __builtin_convertvector(fx, F4), b = __builtin_convertvector(fy, F4);
    const F8 a01 = {a[0], a[0], a[0], a[0], a[1], a[1], a[1], a[1]};
    const F8 a23 = {a[2], a[2], a[2], a[2], a[3], a[3], a[3], a[3]};
    // Along x: {top, top', bottom, bottom'} of each lane (' the coarser level).
    const F8 x01 = r0_01 + a01 * (r1_01 - r0_01), x23 = r0_23 + a23 * (r1_23 - r0_23);
    // The tops and bottoms of the four lanes, the pair of lane l at 2l and 2l + 1.
    const F8 top = __builtin_shuffle(x01, x23, J8{0, 1, 4, 5, 8, 9, 12, 13});
    const F8 bot = __builtin_shuffle(x01, x23, J8{2, 3, 6, 7, 10, 11, 14, 15});
    const F8 bb = {b[0], b[0], b[1], b[1], b[2], b[2], b[3], b[3]};
    const F8 v = top + bb * (bot - top);
    const F4 v0 = {v[0], v[2], v[4], v[6]}, v1 = {v[1], v[3], v[5], v[7]};
    // A weight of 0 for the coarser level where it is not blended in, as lookUp does.
    const float blend = lod.two ? lod.blend : 0.f;
    const F4 result = v0 + F4{blend, blend, blend, blend} * (v1 - v0);
    std::memcpy(out, &result, sizeof result);
  }
  return g;
}

#pragma GCC pop_options

#else  // not x86-64: one by one

int Terrain::Sampler::albedos4Lanes(const double*, const double*, const Lod*, int, float*) { return 0; }

#endif

// (Outside the AVX2 code: albedos() is compiled for every CPU.)
void Terrain::Sampler::albedos4(const double* x, const double* y, const Lod* lods, int groups, float* out) {
  const bool lanes = packets_ && packetMarchAvailable();
  for (int g = 0; g < groups;) {
    // As many groups as lie in the current tile in lanes, then the next one by one (which takes
    // its tile as the current one).
    if (lanes) g += albedos4Lanes(x + 4 * g, y + 4 * g, lods + g, groups - g, out + 4 * g);
    if (g == groups) break;
    lookUp<true>(x + 4 * g, y + 4 * g, 4, lods[g], out + 4 * g);
    ++g;
  }
}

}  // namespace agrivo::sim
