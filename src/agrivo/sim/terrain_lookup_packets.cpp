// The trilinear albedo lookups of Terrain::Sampler::albedosEach (see terrain.h), four points
// at a time (a pixel's sub-samples, or neighbouring rays of a row) in the lanes of vector
// operations (AVX2, on x86-64 CPUs that have it). Each lane does albedos()'s operations in the same order on the same
// values (its texel by the same shift by 2^31, its fractions rounded to float, the bilinear
// pair and the blend in float, no fused multiply-add), so the same values to the bit. Where
// four points do not all lie in the tile of the last lookup at its level, the first is looked
// up by itself (and its tile becomes the current one).

#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

#if defined(__x86_64__)

// Compiled for AVX2 and called only where the CPU has it (packetMarchAvailable); the vectors
// stay inside this file, so the ABI GCC warns about (AVX vectors without AVX) is not used.
// It calls no inline function of the sampler or the standard library but std::vector's
// data() (inlined, also at -O1 under the sanitizers): an out-of-line copy compiled for AVX2
// could be the one the linker keeps for the whole program. (albedosEach, below the AVX2 code,
// calls lookUp; at -O1 its out-of-line copy is compiled here for every CPU.)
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

int Terrain::Sampler::albedosLanes(const double* x, const double* y, const Lod* lods, int count, float* out) {
  const int n = terrain_.options_.tile_texels;
  const int stride = 2 * (n + 1);  // floats from texel column i to i + 1 (pairs), at every level
  const D4 offset = splat(2147483648.0), half = splat(0.5), zero = splat(0.0), size = splat(static_cast<double>(n));
  const LevelTile* tiles = level_tiles_.data();
  const double* inv_texel = inv_texel_.data();
  int k = 0;
  for (; k + 4 <= count; k += 4, x += 4, y += 4, lods += 4, out += 4) {
    // Each lane's level's current tile (one for all four where they share their level, as a
    // flat pixel's sub-samples do).
    const int l0 = lods[0].level;
    const LevelTile& c0 = tiles[l0];
    const bool one_level = lods[1].level == l0 && lods[2].level == l0 && lods[3].level == l0;
    const LevelTile& c1 = one_level ? c0 : tiles[lods[1].level];
    const LevelTile& c2 = one_level ? c0 : tiles[lods[2].level];
    const LevelTile& c3 = one_level ? c0 : tiles[lods[3].level];
    D4 inv, first_x, first_y;
    if (one_level) {
      if (c0.data == nullptr) break;
      inv = splat(inv_texel[l0]);
      first_x = splat(c0.first_x);
      first_y = splat(c0.first_y);
    } else {
      if (c0.data == nullptr || c1.data == nullptr || c2.data == nullptr || c3.data == nullptr) break;
      inv = D4{inv_texel[l0], inv_texel[lods[1].level], inv_texel[lods[2].level], inv_texel[lods[3].level]};
      first_x = D4{c0.first_x, c1.first_x, c2.first_x, c3.first_x};
      first_y = D4{c0.first_y, c1.first_y, c2.first_y, c3.first_y};
    }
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
    const float* const d0 = c0.data + off[0];
    const float* const d1 = c1.data + off[1];
    const float* const d2 = c2.data + off[2];
    const float* const d3 = c3.data + off[3];
    // Lane l's two columns of pairs, {(i, j), (i, j + 1)} and {(i + 1, j), (i + 1, j + 1)}, as
    // bilinearPair reads them; lanes 0 and 1 in the halves of one 8-vector, 2 and 3 in another.
    const F8 r0_01 = join(load4(d0), load4(d1)), r1_01 = join(load4(d0 + stride), load4(d1 + stride));
    const F8 r0_23 = join(load4(d2), load4(d3)), r1_23 = join(load4(d2 + stride), load4(d3 + stride));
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
    const F4 blend = {lods[0].two ? lods[0].blend : 0.f, lods[1].two ? lods[1].blend : 0.f,
                      lods[2].two ? lods[2].blend : 0.f, lods[3].two ? lods[3].blend : 0.f};
    const F4 result = v0 + blend * (v1 - v0);
    std::memcpy(out, &result, sizeof result);
  }
  return k;
}

#pragma GCC pop_options

#else  // not x86-64: one by one

int Terrain::Sampler::albedosLanes(const double*, const double*, const Lod*, int, float*) { return 0; }

#endif

// (Outside the AVX2 code: albedos() is compiled for every CPU.)
void Terrain::Sampler::albedosEach(const double* x, const double* y, const Lod* lods, int count, float* out) {
  const bool lanes = packets_ && packetMarchAvailable();
  for (int k = 0; k < count;) {
    // As many fours as lie in their levels' current tiles in lanes, then the next point one by
    // one, whose tile becomes its level's current one.
    if (lanes) k += albedosLanes(x + k, y + k, lods + k, count - k, out + k);
    if (k == count) break;
    lookUp<true>(x + k, y + k, 1, lods[k], out + k);
    LevelTile& c = level_tiles_[static_cast<std::size_t>(cursor_.level)];
    c.first_x = 2147483648.0 + static_cast<double>(cursor_.origin_x);
    c.first_y = 2147483648.0 + static_cast<double>(cursor_.origin_y);
    c.data = cursor_.data;
    ++k;
  }
}

}  // namespace agrivo::sim
