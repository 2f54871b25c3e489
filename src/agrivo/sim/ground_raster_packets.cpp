// GroundRaster's vector lanes on x86-64 CPUs with AVX2. hits() four rays at a time: the rays
// whose cell the raster found are taken in groups of four, and hitOne's operations are done in
// the lanes of 4-vectors of doubles (hitLanes<4>, ground_raster_hits_lanes.h; eight lanes where
// the CPU has AVX-512, ground_raster_cells16.cpp). And build()'s cells
// set up eight at a time (setUpCells): their corners' projections read as 8-vectors of floats,
// and the set-up's float operations done in their lanes (its diagonal's test in doubles), as
// build() does them one by one.

#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/ground_raster.h"
#include "agrivo/sim/raster_cells.h"

namespace agrivo::sim {

#if defined(__x86_64__)

// Everything below is compiled for AVX2 and called only where the CPU has it (hits() asks
// Terrain::Sampler::packetMarchAvailable); the vectors stay inside this file.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2")

}  // namespace agrivo::sim

#include "agrivo/sim/packet_math.h"

#include "agrivo/sim/ground_raster_hits_lanes.h"

namespace agrivo::sim {

int GroundRaster::hitPackets(const std::size_t* samples, const Eigen::Vector3d* dirs,
                             const double* footprint_angles, const double* t_ends, int count,
                             Terrain::Sampler::SurfaceHit* out, int* left) const {
  return hitLanes<4>(samples, dirs, footprint_angles, t_ends, count, out, left);
}

namespace {
typedef float F8 __attribute__((vector_size(32)));
typedef std::int32_t J8 __attribute__((vector_size(32)));
inline F8 splat8(float x) { return F8{x, x, x, x, x, x, x, x}; }
inline F8 load8(const float* p) {
  F8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
// std::min(a, b) and std::max(a, b), lane by lane (the same operand returned on ties and NaN).
inline F8 vmin8(F8 a, F8 b) { return b < a ? b : a; }
inline F8 vmax8(F8 a, F8 b) { return a < b ? b : a; }
}  // namespace

unsigned GroundRaster::setUpCells(const Grid& g, int ai, int aj, int W2, int H2,
                                  CellSetup* out) const {
  const auto nj = static_cast<std::size_t>(g.nj);
  const std::size_t q00 = g.base + static_cast<std::size_t>(ai) * nj + static_cast<std::size_t>(aj);
  // The corners of cells aj .. aj + 7: (i, j) at q00 + l, (i + 1, j) at q00 + nj + l, (i + 1,
  // j + 1) and (i, j + 1) after them.
  J8 along_ac = {-1, -1, -1, -1, -1, -1, -1, -1};
  if (options_.conservative_diagonal) {
    const F8 h00 = load8(heights_.data() + q00), h10 = load8(heights_.data() + q00 + nj);
    const F8 h01 = load8(heights_.data() + q00 + 1), h11 = load8(heights_.data() + q00 + nj + 1);
    for (int half = 0; half < 2; ++half) {
      const F4 a = {h00[4 * half], h00[4 * half + 1], h00[4 * half + 2], h00[4 * half + 3]};
      const F4 b = {h10[4 * half], h10[4 * half + 1], h10[4 * half + 2], h10[4 * half + 3]};
      const F4 c = {h01[4 * half], h01[4 * half + 1], h01[4 * half + 2], h01[4 * half + 3]};
      const F4 d = {h11[4 * half], h11[4 * half + 1], h11[4 * half + 2], h11[4 * half + 3]};
      const I4 ge = (__builtin_convertvector(a, D4) - __builtin_convertvector(b, D4)) -
                        (__builtin_convertvector(c, D4) - __builtin_convertvector(d, D4)) >=
                    splat(0.0);
      for (int l = 0; l < 4; ++l) along_ac[4 * half + l] = ge[l] ? -1 : 0;
    }
  }
  auto corners = [&](const std::vector<float>& v, F8* p, F8* q, F8* r, F8* s) {
    const F8 v00 = load8(v.data() + q00), v10 = load8(v.data() + q00 + nj);
    const F8 v11 = load8(v.data() + q00 + nj + 1), v01 = load8(v.data() + q00 + 1);
    // Triangles (p, q, r) and (p, r, s): a b c d along ac, b c d a along bd.
    *p = along_ac ? v00 : v10;
    *q = along_ac ? v10 : v11;
    *r = along_ac ? v11 : v01;
    *s = along_ac ? v01 : v00;
  };
  F8 ax, bx, cx, dx, ay, by, cy, dy, wa, wb, wc, wd;
  corners(pu_, &ax, &bx, &cx, &dx);
  corners(pv_, &ay, &by, &cy, &dy);
  corners(pw_, &wa, &wb, &wc, &wd);
  const F8 zero = splat8(0.f), one = splat8(1.f), last_x = splat8(static_cast<float>(W2 - 1)),
           last_y = splat8(static_cast<float>(H2 - 1));
  const F8 lo_x = vmin8(vmin8(ax, bx), vmin8(cx, dx)), hi_x = vmax8(vmax8(ax, bx), vmax8(cx, dx));
  const F8 lo_y = vmin8(vmin8(ay, by), vmin8(cy, dy)), hi_y = vmax8(vmax8(ay, by), vmax8(cy, dy));
  J8 draw = (hi_x >= zero) & (lo_x <= last_x) & (hi_y >= zero) & (lo_y <= last_y);
  const F8 area1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
  const F8 area2 = (cx - ax) * (dy - ay) - (cy - ay) * (dx - ax);
  const J8 abs_mask = {0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF,
                       0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF};
  const J8 ok1 = (F8)((J8)area1 & abs_mask) > splat8(1e-12f),
           ok2 = (F8)((J8)area2 & abs_mask) > splat8(1e-12f);
  draw &= ok1 | ok2;
  const F8 i1 = ok1 ? one / area1 : zero, i2 = ok2 ? one / area2 : zero;
  const F8 pad_x = splat8(1e-3f) * (one + (hi_x - lo_x)),
           pad_y = splat8(1e-3f) * (one + (hi_y - lo_y));
  const F8 lx_raw = lo_x - pad_x, ly_raw = lo_y - pad_y;
  const F8 lx = zero < lx_raw ? lx_raw : zero, ly = zero < ly_raw ? ly_raw : zero;
  // (The lanes not drawn may hold NaN here: their conversions are not used.)
  const J8 lxi = __builtin_convertvector(lx, J8), lyi = __builtin_convertvector(ly, J8);
  const J8 x0 = lxi + (__builtin_convertvector(lxi, F8) < lx ? 1 : 0);
  const J8 y0 = lyi + (__builtin_convertvector(lyi, F8) < ly ? 1 : 0);
  const F8 hx = hi_x + pad_x, hy = hi_y + pad_y;
  const J8 x1 = __builtin_convertvector(last_x < hx ? last_x : hx, J8);
  const J8 y1 = __builtin_convertvector(last_y < hy ? last_y : hy, J8);
  draw &= (x0 <= x1) & (y0 <= y1);
  const int drawn = __builtin_ia32_movmskps256((F8)draw);
  if (drawn == 0) return 0;
  const F8 s1a = (by - cy) * i1, s1b = (cy - ay) * i1, s2a = (cy - dy) * i2, s2d = (ay - cy) * i2;
  const F8 t1a = (cx - bx) * i1, t1b = (ax - cx) * i1, t2a = (dx - cx) * i2, t2d = (cx - ax) * i2;
  const F8 fx = __builtin_convertvector(x0, F8), fy0 = __builtin_convertvector(y0, F8);
  const F8 minus_one = splat8(-1.f);
  const F8 r1a = ok1 ? ((bx - fx) * (cy - fy0) - (by - fy0) * (cx - fx)) * i1 : minus_one;
  const F8 r1b = ok1 ? ((cx - fx) * (ay - fy0) - (cy - fy0) * (ax - fx)) * i1 : minus_one;
  const F8 r2a = ok2 ? ((cx - fx) * (dy - fy0) - (cy - fy0) * (dx - fx)) * i2 : minus_one;
  const F8 r2d = ok2 ? ((ax - fx) * (cy - fy0) - (ay - fy0) * (cx - fx)) * i2 : minus_one;
  for (int l = 0; l < 8; ++l) {
    if (!(drawn >> l & 1)) continue;
    CellSetup& c = out[l];
    c.x0 = x0[l];
    c.x1 = x1[l];
    c.y0 = y0[l];
    c.y1 = y1[l];
    c.r1a = r1a[l];
    c.r1b = r1b[l];
    c.r2a = r2a[l];
    c.r2d = r2d[l];
    c.s1a = s1a[l];
    c.s1b = s1b[l];
    c.s2a = s2a[l];
    c.s2d = s2d[l];
    c.t1a = t1a[l];
    c.t1b = t1b[l];
    c.t2a = t2a[l];
    c.t2d = t2d[l];
    c.wa = wa[l];
    c.wb = wb[l];
    c.wc = wc[l];
    c.wd = wd[l];
    c.id = static_cast<std::int32_t>((ai << 16) | (aj + l));
  }
  return static_cast<unsigned>(drawn);
}

#pragma GCC pop_options

#else  // not x86-64: one by one (setUpCells is not called)

unsigned GroundRaster::setUpCells(const Grid&, int, int, int, int, CellSetup*) const { return 0; }

int GroundRaster::hitPackets(const std::size_t* samples, const Eigen::Vector3d* dirs,
                             const double* footprint_angles, const double* t_ends, int count,
                             Terrain::Sampler::SurfaceHit* out, int* left) const {
  return hitEach(samples, dirs, footprint_angles, t_ends, count, out, left);
}

#endif

}  // namespace agrivo::sim
