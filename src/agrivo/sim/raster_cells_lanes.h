#pragma once
// The set-up of a run of a grid row's cells in the lanes of float vectors (build()'s setUp, in
// its operations and order, lane by lane), written once for any width: setUpCellLanes<F, J>.
// ground_raster_packets.cpp takes eight cells at a time (AVX2, setUpCells), and
// ground_raster_cells16.cpp sixteen (AVX-512, drawCells16).
//
// Include it only from those two files, inside their `#pragma GCC target` regions, after
// packet_math.h (vmin, vmax) and after declaring laneBits(J) for their mask type (lane k's sign
// bit at bit k). Its names have internal linkage.

#include <cstddef>
#include <cstring>

namespace agrivo::sim {
namespace {

/// A run of cells set up: those to draw (`draw`, a mask), each one's box of sub-samples
/// [x0, x1] x [y0, y1], the barycentric weights of its triangles at (x0, y0), their steps along
/// x and y, and the 1 / depth of its corners p, q, r, s (CellSetup's fields, in lanes).
template <class F, class J>
struct CellLanes {
  J draw, x0, x1, y0, y1;
  F r1a, r1b, r2a, r2d, s1a, s1b, s2a, s2d, t1a, t1b, t2a, t2d, wa, wb, wc, wd;
};

template <class F>
inline F loadLanes(const float* p) {
  F v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

/// The cells whose corners (i, j) lie at pu[q00 + l], (i + 1, j) at q00 + nj + l, (i + 1, j + 1)
/// and (i, j + 1) after them, each split along ac where along_ac (else along bd), set up for
/// drawing into sub-sample columns [0, W2) and rows [Y0, H2), their back-facing triangles
/// left out where cull_back (as build()'s setUp); false: none of them covers a sub-sample there.
template <class F, class J>
inline bool setUpCellLanes(const float* pu, const float* pv, const float* pw, std::size_t q00, std::size_t nj,
                           J along_ac, int W2, int Y0, int H2, bool cull_back, CellLanes<F, J>* c) {
  auto corners = [&](const float* v, F* p, F* q, F* r, F* s) {
    const F v00 = loadLanes<F>(v + q00), v10 = loadLanes<F>(v + q00 + nj);
    const F v11 = loadLanes<F>(v + q00 + nj + 1), v01 = loadLanes<F>(v + q00 + 1);
    // Triangles (p, q, r) and (p, r, s): a b c d along ac, b c d a along bd.
    *p = along_ac ? v00 : v10;
    *q = along_ac ? v10 : v11;
    *r = along_ac ? v11 : v01;
    *s = along_ac ? v01 : v00;
  };
  F ax, bx, cx, dx, ay, by, cy, dy;
  corners(pu, &ax, &bx, &cx, &dx);
  corners(pv, &ay, &by, &cy, &dy);
  const F zero = F{} + 0.f, one = F{} + 1.f, last_x = F{} + static_cast<float>(W2 - 1),
          first_y = F{} + static_cast<float>(Y0), last_y = F{} + static_cast<float>(H2 - 1);
  const F lo_x = vmin(vmin(ax, bx), vmin(cx, dx)), hi_x = vmax(vmax(ax, bx), vmax(cx, dx));
  const F lo_y = vmin(vmin(ay, by), vmin(cy, dy)), hi_y = vmax(vmax(ay, by), vmax(cy, dy));
  J draw = (hi_x >= zero) & (lo_x <= last_x) & (hi_y >= first_y) & (lo_y <= last_y);
  if (laneBits(draw) == 0) return false;
  const F area1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
  const F area2 = (cx - ax) * (dy - ay) - (cy - ay) * (dx - ax);
  const J abs_mask = J{} + 0x7FFFFFFF;
  const F min_area = F{} + 1e-12f;
  const J ok1 = cull_back ? (area1 < -min_area) : ((F)((J)area1 & abs_mask) > min_area);
  const J ok2 = cull_back ? (area2 < -min_area) : ((F)((J)area2 & abs_mask) > min_area);
  draw &= ok1 | ok2;
  const F pad_x = (F{} + 1e-3f) * (one + (hi_x - lo_x)), pad_y = (F{} + 1e-3f) * (one + (hi_y - lo_y));
  const F lx_raw = lo_x - pad_x, ly_raw = lo_y - pad_y;
  const F lx = zero < lx_raw ? lx_raw : zero, ly = first_y < ly_raw ? ly_raw : first_y;
  // (The lanes not drawn may hold NaN here: their conversions are not used.)
  const J lxi = __builtin_convertvector(lx, J), lyi = __builtin_convertvector(ly, J);
  c->x0 = lxi + (__builtin_convertvector(lxi, F) < lx ? 1 : 0);
  c->y0 = lyi + (__builtin_convertvector(lyi, F) < ly ? 1 : 0);
  const F hx = hi_x + pad_x, hy = hi_y + pad_y;
  c->x1 = __builtin_convertvector(last_x < hx ? last_x : hx, J);
  c->y1 = __builtin_convertvector(last_y < hy ? last_y : hy, J);
  draw &= (c->x0 <= c->x1) & (c->y0 <= c->y1);
  c->draw = draw;
  if (laneBits(draw) == 0) return false;
  corners(pw, &c->wa, &c->wb, &c->wc, &c->wd);
  const F i1 = ok1 ? one / area1 : zero, i2 = ok2 ? one / area2 : zero;
  c->s1a = (by - cy) * i1;
  c->s1b = (cy - ay) * i1;
  c->s2a = (cy - dy) * i2;
  c->s2d = (ay - cy) * i2;
  c->t1a = (cx - bx) * i1;
  c->t1b = (ax - cx) * i1;
  c->t2a = (dx - cx) * i2;
  c->t2d = (cx - ax) * i2;
  const F fx = __builtin_convertvector(c->x0, F), fy0 = __builtin_convertvector(c->y0, F);
  const F minus_one = F{} - 1.f;
  c->r1a = ok1 ? ((bx - fx) * (cy - fy0) - (by - fy0) * (cx - fx)) * i1 : minus_one;
  c->r1b = ok1 ? ((cx - fx) * (ay - fy0) - (cy - fy0) * (ax - fx)) * i1 : minus_one;
  c->r2a = ok2 ? ((cx - fx) * (dy - fy0) - (cy - fy0) * (dx - fx)) * i2 : minus_one;
  c->r2d = ok2 ? ((ax - fx) * (cy - fy0) - (ay - fy0) * (cx - fx)) * i2 : minus_one;
  return true;
}

/// Lane l of a run of cells set up, as one CellSetup with its id.
template <class F, class J>
inline CellSetup cellOfLane(const CellLanes<F, J>& c, int l, std::int32_t id) {
  CellSetup s;
  s.x0 = c.x0[l];
  s.x1 = c.x1[l];
  s.y0 = c.y0[l];
  s.y1 = c.y1[l];
  s.r1a = c.r1a[l];
  s.r1b = c.r1b[l];
  s.r2a = c.r2a[l];
  s.r2d = c.r2d[l];
  s.s1a = c.s1a[l];
  s.s1b = c.s1b[l];
  s.s2a = c.s2a[l];
  s.s2d = c.s2d[l];
  s.t1a = c.t1a[l];
  s.t1b = c.t1b[l];
  s.t2a = c.t2a[l];
  s.t2d = c.t2d[l];
  s.wa = c.wa[l];
  s.wb = c.wb[l];
  s.wc = c.wc[l];
  s.wd = c.wd[l];
  s.id = id;
  return s;
}

}  // namespace
}  // namespace agrivo::sim
