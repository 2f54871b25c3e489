// GroundRaster's vector lanes. hits() four rays at a time: the rays whose cell the raster found are
// taken in groups of four, and hitOne's operations (the check of the footprint's level, the 2D DDA
// from the cell found, each cell's maximum and quadratic, the checks that leave a ray to the march)
// are done in the lanes of 4-vectors of doubles (AVX2, on x86-64 CPUs that have it), on the
// same values and in the same order, so the hits are hitOne's to the bit. A lane whose ray is
// done (found, or left to the march) idles until the group's last one is. And build()'s cells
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

namespace agrivo::sim {

int GroundRaster::hitPackets(const std::size_t* samples, const Eigen::Vector3d* dirs,
                             const double* footprint_angles, const double* t_ends, int count,
                             Terrain::Sampler::SurfaceHit* out, int* left) const {
  constexpr int kChunk = 64;
  const D4 zero = splat(0.0), one = splat(1.0), inf = splat(kInf), minus_inf = splat(-kInf);
  const double oz = o_.z();
  const float* heights = heights_.data();
  const bool one_grid = grids_.size() == 1;
  int n_left = 0;
  for (int base = 0; base < count; base += kChunk) {
    const int m = count - base < kChunk ? count - base : kChunk;
    // The rays with a cell, in order; the others met nothing (an empty range) or are left.
    int cand[kChunk];
    bool leave[kChunk];
    int n_cand = 0;
    for (int i = 0; i < m; ++i) {
      const int k = base + i;
      leave[i] = false;
      if (!(t_ends[k] > 0.0)) {
        out[k] = Terrain::Sampler::SurfaceHit();
      } else if (!hasCell(samples[k])) {
        leave[i] = true;
      } else {
        cand[n_cand++] = i;
      }
    }
    for (int c = 0; c < n_cand; c += 4) {
      const int lanes = n_cand - c < 4 ? n_cand - c : 4;
      // Each lane's ray, cell and grid (a missing lane repeats the group's first ray). Mostly
      // four consecutive rays of consecutive sub-samples in one grid: loaded as vectors.
      D4 dx, dy, dz, fa, t_end, ai, aj, inv_texel, gx, gy, gbase, gni, gnj, r_lo, r_hi;
      I4 live = {-1, -1, -1, -1};
      const int k0 = base + cand[c];
      const std::size_t s0 = samples[k0];
      const bool run = lanes == 4 && cand[c + 3] == cand[c] + 3 && samples[k0 + 1] == s0 + 1 &&
                       samples[k0 + 2] == s0 + 2 && samples[k0 + 3] == s0 + 3;
      if (run && one_grid) {
        loadDirs(dirs + k0, &dx, &dy, &dz);
        std::memcpy(&fa, footprint_angles + k0, sizeof fa);
        std::memcpy(&t_end, t_ends + k0, sizeof t_end);
        J4 id;
        std::memcpy(&id, cell_.data() + s0, sizeof id);
        ai = __builtin_convertvector(id >> 16, D4);
        aj = __builtin_convertvector(id & 0xFFFF, D4);
        const Grid& g = grids_[0];
        inv_texel = splat(g.inv_texel);
        gx = splat(g.gx);
        gy = splat(g.gy);
        gbase = splat(static_cast<double>(g.base));
        gni = splat(g.ni);
        gnj = splat(g.nj);
        r_lo = splat(g.r_lo);
        r_hi = splat(g.r_hi);
      } else {
        for (int l = 0; l < 4; ++l) {
          const int k = base + cand[c + (l < lanes ? l : 0)];
          const std::size_t smp = samples[k];
          const std::int32_t id = cell_[smp];
          const Grid& g = grids_[one_grid ? 0 : level_[smp]];
          dx[l] = dirs[k].x();
          dy[l] = dirs[k].y();
          dz[l] = dirs[k].z();
          fa[l] = footprint_angles[k];
          t_end[l] = t_ends[k];
          ai[l] = static_cast<double>(id >> 16);
          aj[l] = static_cast<double>(id & 0xFFFF);
          inv_texel[l] = g.inv_texel;
          gx[l] = g.gx;
          gy[l] = g.gy;
          gbase[l] = static_cast<double>(g.base);
          gni[l] = g.ni;
          gnj[l] = g.nj;
          r_lo[l] = g.r_lo;
          r_hi[l] = g.r_hi;
          live[l] = l < lanes ? -1 : 0;
        }
      }
      // hitOne's set-up, lane by lane (std::max(a, b) is a < b ? b : a, std::min(a, b) b < a ? b :
      // a).
      const D4 inv_dz = one / dz;
      const D4 t_top_raw = (splat(max_h_) - oz) * inv_dz;
      const D4 t_top = zero < t_top_raw ? t_top_raw : zero;
      const D4 t_bot = (splat(min_h_) - oz) * inv_dz;
      const D4 t_last = t_end < t_bot ? t_end : t_bot;
      live &= (t_top * fa * inv_texel0_ >= r_lo) & (t_last * fa * inv_texel0_ < r_hi);
      const D4 du = dx * inv_texel, dw = dy * inv_texel;
      const I4 pos_x = du > zero, pos_y = dw > zero;
      const D4 sx = pos_x ? one : -one, sy = pos_y ? one : -one;
      const I4 has_x = du != zero, has_y = dw != zero;
      const D4 inv_x = one / du, inv_y = one / dw;  // (+-inf where du or dw is 0: not used there)
      const D4 step_x = has_x ? vabs(inv_x) : inf, step_y = has_y ? vabs(inv_y) : inf;
      const D4 enter_x = has_x ? ((ai + (pos_x ? zero : one)) - gx) * inv_x : minus_inf;
      const D4 enter_y = has_y ? ((aj + (pos_y ? zero : one)) - gy) * inv_y : minus_inf;
      D4 fx_exit = has_x ? enter_x + step_x : inf, fy_exit = has_y ? enter_y + step_y : inf;
      const D4 enter = enter_x < enter_y ? enter_y : enter_x;
      const D4 ta = t_top < enter ? enter : t_top;
      const D4 exit = fy_exit < fx_exit ? fy_exit : fx_exit;
      const D4 tb = exit < t_bot ? exit : t_bot;
      live &= ta < tb;
      // The walk: each live lane looks at its cell, and goes on to the next one until it finds
      // its crossing or is left to the march.
      D4 fi = ai, fj = aj, t_in = ta, t_out = tb;
      D4 tau = splat(-1.0), e10 = zero, e01 = zero, kk = zero, ua = zero, wa = zero;
      I4 found = live & ~live;
      for (int step = 0; step < kForward && any(live); ++step) {
        // The cell's corners (a lane not walking reads its ray's first cell, in its grid).
        const D4 at = gbase + (live ? fi : ai) * gnj + (live ? fj : aj);
        F4 v00, v10, v01, v11;
        const float* const corner[4] = {
            heights + static_cast<std::size_t>(at[0]), heights + static_cast<std::size_t>(at[1]),
            heights + static_cast<std::size_t>(at[2]), heights + static_cast<std::size_t>(at[3])};
        const std::size_t strides[4] = {
            static_cast<std::size_t>(gnj[0]), static_cast<std::size_t>(gnj[1]),
            static_cast<std::size_t>(gnj[2]), static_cast<std::size_t>(gnj[3])};
        cellCorners(corner, strides, &v00, &v10, &v01, &v11);
        const I4 above = splat(oz) + t_out * dz > cellMax(v00, v10, v01, v11);
        const D4 c_ua = gx + t_in * du - fi;
        const D4 c_wa = gy + t_in * dw - fj;
        const CellCrossing x =
            cellCrossing(v00, v10, v01, v11, c_ua, c_wa, oz + t_in * dz, dz, du, dw);
        const D4 root = firstBilinearRoots(x.f0, x.f1, x.f2, t_out - t_in);
        const D4 c_tau = above ? splat(-2.0) : (x.f0 <= zero ? zero : root);
        const I4 hit = live & (c_tau >= zero);
        tau = hit ? c_tau : tau;
        e10 = hit ? x.e10 : e10;
        e01 = hit ? x.e01 : e01;
        kk = hit ? x.kk : kk;
        ua = hit ? c_ua : ua;
        wa = hit ? c_wa : wa;
        found |= hit;
        live &= ~hit;
        // No crossing in this cell: on to the next, unless the walk or the relief ends here.
        live &= (step + 1 < kForward ? -1 : 0) & (t_out < t_bot);
        const I4 along_x = fx_exit <= fy_exit;
        const I4 move_x = live & along_x, move_y = live & ~along_x;
        fi = move_x ? fi + sx : fi;
        fx_exit = move_x ? fx_exit + step_x : fx_exit;
        fj = move_y ? fj + sy : fj;
        fy_exit = move_y ? fy_exit + step_y : fy_exit;
        live &= (fi >= zero) & (fj >= zero) & (fi + one < gni) &
                (fj + one < gnj);  // off the grid: march it
        const D4 next_exit = fy_exit < fx_exit ? fy_exit : fx_exit;
        const D4 next_out = next_exit < t_bot ? next_exit : t_bot;
        t_in = live ? t_out : t_in;
        t_out = live ? next_out : t_out;
        live &= t_in < t_out;
      }
      // Entering a cell below its surface: the ray crossed it before (the raster's rounding).
      found &= ~((tau == zero) & (t_in > t_top));
      const D4 t = t_in + tau;
      const D4 dzdx = (e10 + kk * (wa + tau * dw)) * inv_texel;
      const D4 dzdy = (e01 + kk * (ua + tau * du)) * inv_texel;
      // The march, up to t_end, would find this crossing, or none beyond t_end.
      const I4 within = t < t_end;
      const D4 t_out_v = within ? t : splat(-1.0);
      const D4 dzdx_out = within ? dzdx : zero, dzdy_out = within ? dzdy : zero;
      if (run) {
        storeHits(out + k0, found, t_out_v, dzdx_out, dzdy_out);
        for (int l = 0; l < 4; ++l) leave[cand[c + l]] = !found[l];
      } else {
        for (int l = 0; l < lanes; ++l) {
          const int i = cand[c + l];
          if (found[l])
            out[base + i] = Terrain::Sampler::SurfaceHit{t_out_v[l], dzdx_out[l], dzdy_out[l]};
          else
            leave[i] = true;
        }
      }
    }
    for (int i = 0; i < m; ++i)
      if (leave[i]) left[n_left++] = base + i;
  }
  return n_left;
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
