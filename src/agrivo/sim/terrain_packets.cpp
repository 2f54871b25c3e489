// The four-lane ray march of Terrain::Sampler::firstHits (see terrain.h): the sub-samples of
// one pixel, nearly parallel rays, cross nearly the same cells of the same level and tile, so
// their set-up, their cell steps and their quadratics are computed in the lanes of one vector
// operation each (GCC's generic vectors: AVX or SSE2 pairs on x86-64, NEON pairs on arm64).
//
// Each lane does the one-by-one march's operations in the same order (so the same roots from
// the same coefficients), with three differences that change no cell crossed:
//  - it looks at every cell along the ray in its tile from where the ray descends to the
//    tile's maximum, instead of skipping the 8x8 blocks the ray passes above (a cell the ray
//    passes above has no crossing either way); the coefficients of a block's first cell are
//    then taken at the cell's boundary rather than at the block's maximum, a rounding-level
//    difference;
//  - a ray that would leave its tile, or take a coarser level where it enters a block (as the
//    march does: levelFor at the block's entry), is handed to the one-by-one march there, at
//    the same parameter the march goes on from (the entry plus its nudge);
//  - so is every ray of four that start at different levels or in different tiles.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

#if defined(__x86_64__)

bool Terrain::Sampler::packetMarchAvailable() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
}

// Everything below is compiled for AVX2 (4-vectors of doubles in one register) and called only
// where the CPU has it (packetMarchAvailable). Its helpers take and return such vectors; they
// are internal to this file, so the ABI GCC warns about (AVX vectors without AVX) is not used.
// No templates of the standard library are instantiated here: an out-of-line copy compiled for
// AVX2 could be the one the linker keeps for the whole program.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2")

namespace {

typedef double D4 __attribute__((vector_size(32)));
typedef std::int64_t I4 __attribute__((vector_size(32)));
typedef float F4 __attribute__((vector_size(16)));
typedef std::int32_t J4 __attribute__((vector_size(16)));

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kBlock = Terrain::kBlock;
static_assert((kBlock & (kBlock - 1)) == 0, "blocks of a power of two cells");

inline D4 splat(double x) { return D4{x, x, x, x}; }
inline I4 splatI(std::int64_t x) { return I4{x, x, x, x}; }
inline bool any(I4 m) { return __builtin_ia32_movmskpd256((D4)m) != 0; }
// std::min(a, b) and std::max(a, b), lane by lane (the same operand returned on ties).
inline D4 vmin(D4 a, D4 b) { return b < a ? b : a; }
inline D4 vmax(D4 a, D4 b) { return a < b ? b : a; }
inline std::int64_t clampIndex(std::int64_t i, std::int64_t lo, std::int64_t hi) {
  return i < lo ? lo : (hi < i ? hi : i);
}
inline D4 vabs(D4 a) { return (D4)((I4)a & splatI(0x7FFFFFFFFFFFFFFF)); }
inline D4 vcopysign(D4 mag, D4 sign) {
  return (D4)(((I4)mag & splatI(0x7FFFFFFFFFFFFFFF)) | ((I4)sign & splatI(static_cast<std::int64_t>(0x8000000000000000ull))));
}

// firstBilinearRoot (bilinear_root.h) lane by lane: the same operations, the branches taken
// as selects.
inline D4 firstBilinearRoots(D4 f0, D4 f1, D4 f2, D4 len) {
  const D4 zero = splat(0.0), minus_one = splat(-1.0);
  auto f = [&](D4 tau) { return f0 + tau * (f1 + tau * f2); };
  D4 hi = len;
  D4 f_hi = f(len);
  const I4 above = ~(f_hi <= zero);
  const D4 tv = -f1 / (splat(2.0) * f2);
  const D4 f_v = f(tv);
  const I4 dips = (f2 > zero) & (tv > zero) & (tv < len) & (f_v <= zero);
  const I4 none = above & ~dips;
  hi = above ? tv : hi;
  f_hi = above ? f_v : f_hi;
  const I4 quadratic = vabs(f2) * hi * hi > splat(1e-9) * (vabs(f0) + vabs(f_hi));
  const D4 disc = vmax(zero, f1 * f1 - splat(4.0) * f2 * f0);
  D4 root = zero;
  for (int k = 0; k < 4; ++k) root[k] = __builtin_sqrt(disc[k]);
  const D4 q = splat(-0.5) * (f1 + vcopysign(root, f1));
  const D4 r1 = q / f2;
  const D4 r2 = q != zero ? f0 / q : r1;
  const D4 slack = splat(1e-9) * hi + splat(1e-15);
  D4 best = splat(kInf);
  best = (r1 >= -slack) & (r1 <= hi + slack) ? r1 : best;
  best = (r2 >= -slack) & (r2 <= hi + slack) ? vmin(best, r2) : best;
  // std::clamp(best, 0, hi)
  const D4 clamped = best < zero ? zero : (hi < best ? hi : best);
  D4 tau = quadratic & (best < splat(kInf)) ? clamped : minus_one;
  tau = tau >= zero ? tau : f0 * hi / (f0 - f_hi);
  return none ? minus_one : tau;
}

}  // namespace

int Terrain::Sampler::marchPackets(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count,
                                   const double* t0s, const double* t1s, const double* pixel_angles,
                                   SurfaceHit* hits, int* left, double* left_t0) {
  const double oz = o.z();
  const double max_h = terrain_.max_h_, min_h = terrain_.min_h_;
  const int n = terrain_.options_.tile_texels;
  const std::int64_t stride = n + 1;
  const int levels = terrain_.options_.levels;
  const D4 zero = splat(0.0), inf = splat(kInf);
  int n_left = 0;
  // Where a ray leaves [lo, lo + width) along one axis (+inf if parallel to it): as the march.
  auto leaveAt = [](double g0, double inv_dg, std::int64_t lo, int width) {
    if (inv_dg > 0.0) return (static_cast<double>(lo + width) - g0) * inv_dg;
    if (inv_dg < 0.0) return (static_cast<double>(lo) - g0) * inv_dg;
    return kInf;
  };

  const int full = count - count % 4;
  for (int base = 0; base < full; base += 4) {
    D4 dx, dy, dz, t0v, t1v, pa;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d& d = dirs[base + k];
      dx[k] = d.x();
      dy[k] = d.y();
      dz[k] = d.z();
      t0v[k] = t0s[base + k];
      t1v[k] = t1s[base + k];
      pa[k] = pixel_angles[base + k];
      hits[base + k] = SurfaceHit();
    }
    auto handOff = [&](int k, double t0) {
      left[n_left] = base + k;
      left_t0[n_left] = t0;
      ++n_left;
    };
    // A ray that does not descend, or whose range misses the relief, meets nothing.
    const I4 descends = dz < zero;
    const D4 inv_dz = splat(1.0) / dz;
    const D4 ts = vmax(t0v, (splat(max_h) - oz) * inv_dz);
    const D4 te = vmin(t1v, (splat(min_h) - oz) * inv_dz);
    I4 live = descends & (ts < te);
    if (!any(live)) continue;
    // One level and one tile for all four where they start; otherwise the march takes them.
    int level = -1;
    bool together = true;
    for (int k = 0; k < 4; ++k) {
      if (!live[k]) continue;
      const int l = static_cast<int>(levelFor(ts[k] * pa[k]));
      if (level < 0) level = l;
      together = together && l == level;
    }
    const double inv = inv_texel_[static_cast<std::size_t>(level)];
    const double texel = texel_[static_cast<std::size_t>(level)];
    const double gx0 = o.x() * inv - 0.5, gy0 = o.y() * inv - 0.5;
    const D4 du = dx * inv, dw = dy * inv;
    std::int64_t gi[4], gj[4], ix = 0, iy = 0;
    bool first = true;
    for (int k = 0; together && k < 4; ++k) {
      if (!live[k]) continue;
      gi[k] = floorTexel(gx0 + ts[k] * du[k]);
      gj[k] = floorTexel(gy0 + ts[k] * dw[k]);
      if (first) {
        ix = gi[k] >> shift_;
        iy = gj[k] >> shift_;
        first = false;
      }
      together = (gi[k] >> shift_) == ix && (gj[k] >> shift_) == iy;
    }
    if (!together) {
      for (int k = 0; k < 4; ++k)
        if (live[k]) handOff(k, t0v[k]);
      continue;
    }
    const Tile& tile = fetch(level, ix, iy);
    const std::int64_t ti0 = ix << shift_, tj0 = iy << shift_;
    const double px0 = gx0 - static_cast<double>(ti0), py0 = gy0 - static_cast<double>(tj0);
    const I4 up_x = dx > zero, up_y = dy > zero;  // -1 where the ray goes towards +x (+y), else 0
    const D4 inv_dx = vabs(dx) > splat(1e-300) ? splat(1.0) / dx : zero;
    const D4 inv_dy = vabs(dy) > splat(1e-300) ? splat(1.0) / dy : zero;
    const D4 inv_du = inv_dx * texel, inv_dw = inv_dy * texel;
    const D4 step_x = inv_du != zero ? vabs(inv_du) : inf;
    const D4 step_y = inv_dw != zero ? vabs(inv_dw) : inf;
    const D4 inf_x = inv_dx != zero ? zero : inf, inf_y = inv_dy != zero ? zero : inf;
    const D4 nudge = splat(1e-4) * vmin(step_x, step_y);
    // From here on the footprint may ask for a coarser level (as the march's t_level_up).
    const D4 t_level_up =
        level + 1 < levels ? (pa > zero ? splat(texel_[static_cast<std::size_t>(level + 1)]) / pa : inf) : inf;
    // Down to the tile's maximum, where the ray passes above it (as the march's locate; one
    // that leaves the tile first goes on in the march from the next tile).
    const double tile_max = static_cast<double>(tile.max_height);
    D4 ta = ts;
    // The lanes' cells (i, j) in the tile, as doubles (exact integers: all their arithmetic and
    // tests are then native vector operations), and how many cells along x and y each is from
    // the edge of its 8 x 8 block in the direction it goes.
    D4 ci = zero, cj = zero, edge_x = zero, edge_y = zero;
    for (int k = 0; k < 4; ++k) {
      if (!live[k]) continue;
      double t = ts[k];
      if (oz + t * dz[k] > tile_max) {
        const double leave_x = leaveAt(gx0, inv_du[k], ti0, n), leave_y = leaveAt(gy0, inv_dw[k], tj0, n);
        const double t_tile = leave_y < leave_x ? leave_y : leave_x;  // std::min
        const double t_below = (tile_max - oz) * inv_dz[k];
        if (t_below >= t_tile) {
          handOff(k, t_tile + nudge[k]);
          live[k] = 0;
          continue;
        }
        t = t_below;
        gi[k] = clampIndex(floorTexel(gx0 + t * du[k]), ti0, ti0 + n - 1);
        gj[k] = clampIndex(floorTexel(gy0 + t * dw[k]), tj0, tj0 + n - 1);
      }
      ta[k] = t;
      const std::int64_t i = gi[k] - ti0, j = gj[k] - tj0;
      ci[k] = static_cast<double>(i);
      cj[k] = static_cast<double>(j);
      // Cells to the block's edge: the cell's index within its block, from the far side.
      const auto bi = static_cast<int>(i & (kBlock - 1)), bj = static_cast<int>(j & (kBlock - 1));
      edge_x[k] = dx[k] > 0.0 ? kBlock - bi : bi + 1;
      edge_y[k] = dy[k] > 0.0 ? kBlock - bj : bj + 1;
    }
    // The cell walk, one cell a round for each lane still walking.
    const D4 one = splat(1.0);
    const D4 si = up_x ? one : -one, sj = up_y ? one : -one;
    const D4 up_xd = up_x ? one : zero, up_yd = up_y ? one : zero;
    D4 tx = (ci + up_xd - px0) * inv_du + inf_x;
    D4 ty = (cj + up_yd - py0) * inv_dw + inf_y;
    const D4 block = splat(kBlock), last = splat(n - 1);
    const float* h = tile.height.data();
    const D4 stride_d = splat(static_cast<double>(stride));
    I4 active = live;
    while (any(active)) {
      const D4 tb = vmin(vmin(tx, ty), te);
      const J4 idx = __builtin_convertvector(active ? ci * stride_d + cj : zero, J4);
      F4 v00, v10, v01, v11;
      for (int k = 0; k < 4; ++k) {
        const float* c = h + idx[k];
        v00[k] = c[0];
        v10[k] = c[stride];
        v01[k] = c[1];
        v11[k] = c[stride + 1];
      }
      const F4 m0 = v00 < v10 ? v10 : v00, m1 = v01 < v11 ? v11 : v01;
      const D4 cmax = __builtin_convertvector(m0 < m1 ? m1 : m0, D4);
      const I4 below = active & (splat(oz) + tb * dz <= cmax);
      if (any(below)) {
        const D4 a00 = __builtin_convertvector(v00, D4), a10 = __builtin_convertvector(v10, D4),
                 a01 = __builtin_convertvector(v01, D4), a11 = __builtin_convertvector(v11, D4);
        const D4 ua = px0 + ta * du - ci;
        const D4 wa = py0 + ta * dw - cj;
        const D4 e10 = a10 - a00, e01 = a01 - a00;
        const D4 kk = a00 - a10 - a01 + a11;
        const D4 f0 = oz + ta * dz - (a00 + e10 * ua + e01 * wa + kk * ua * wa);
        const D4 f1 = dz - (e10 + kk * wa) * du - (e01 + kk * ua) * dw;
        const D4 f2 = -kk * du * dw;
        const D4 root = firstBilinearRoots(f0, f1, f2, vmax(tb - ta, zero));
        const D4 tau = f0 <= zero ? zero : root;
        const I4 hit = below & (tau >= zero);
        if (any(hit)) {
          for (int k = 0; k < 4; ++k) {
            if (!hit[k]) continue;
            SurfaceHit& s = hits[base + k];
            s.t = ta[k] + tau[k];
            s.dzdx = (e10[k] + kk[k] * (wa[k] + tau[k] * dw[k])) * inv;
            s.dzdy = (e01[k] + kk[k] * (ua[k] + tau[k] * du[k])) * inv;
          }
          active &= ~hit;
        }
      }
      // On to the next cell; a ray whose range ends in this cell met nothing.
      active &= tb < te;
      const I4 along_x = tx <= ty;
      const I4 move_x = active & along_x, move_y = active & ~along_x;
      ci = move_x ? ci + si : ci;
      cj = move_y ? cj + sj : cj;
      ta = active ? tb : ta;
      tx = move_x ? tx + step_x : tx;
      ty = move_y ? ty + step_y : ty;
      edge_x = move_x ? edge_x - one : edge_x;
      edge_y = move_y ? edge_y - one : edge_y;
      // Into another block: where the march would look at the level again, or take the next
      // tile, it goes on instead.
      const I4 new_x = edge_x == zero, new_y = edge_y == zero;
      const I4 new_block = new_x | new_y;
      edge_x = new_x ? block : edge_x;
      edge_y = new_y ? block : edge_y;
      if (any(new_block)) {
        const I4 out = (ci < zero) | (ci > last) | (cj < zero) | (cj > last);
        const I4 leave = new_block & (out | ~(tb < t_level_up));
        if (any(leave)) {
          for (int k = 0; k < 4; ++k)
            if (leave[k]) handOff(k, tb[k] + nudge[k]);
          active &= ~leave;
        }
      }
    }
  }
  for (int k = full; k < count; ++k) {
    hits[k] = SurfaceHit();
    left[n_left] = k;
    left_t0[n_left] = t0s[k];
    ++n_left;
  }
  return n_left;
}

#pragma GCC pop_options

#else  // not x86-64: the one-by-one march only

bool Terrain::Sampler::packetMarchAvailable() { return false; }

int Terrain::Sampler::marchPackets(const Eigen::Vector3d&, const Eigen::Vector3d*, int count, const double* t0s,
                                   const double*, const double*, SurfaceHit* hits, int* left, double* left_t0) {
  for (int k = 0; k < count; ++k) {
    hits[k] = SurfaceHit();
    left[k] = k;
    left_t0[k] = t0s[k];
  }
  return count;
}

#endif

}  // namespace agrivo::sim
