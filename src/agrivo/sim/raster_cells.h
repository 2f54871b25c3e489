#pragma once
// One bilinear cell of GroundRaster::build drawn into the sub-samples (step 3 of
// ground_raster.h): what a cell's two triangles need to be drawn (CellSetup, from its corners'
// projections), and the drawing itself (drawCell), shared by build()'s cell loop and its
// eight-lane set-up (ground_raster_packets.cpp). Internal to the simulator.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "agrivo/sim/ground_raster.h"  // NearestCell

namespace agrivo::sim {

/// A cell ready to draw: the sub-samples of its box [x0, x1] x [y0, y1] (x, y: sub-sample
/// columns and rows), the barycentric weights of its triangles pqr and prs at (x0, y0) and
/// their steps along x and y (see build()), the 1 / depth of its corners p, q, r, s, and its id.
struct CellSetup {
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  float r1a = 0.f, r1b = 0.f, r2a = 0.f, r2d = 0.f;  // weights of p, q in pqr and of p, s in prs
  float s1a = 0.f, s1b = 0.f, s2a = 0.f, s2d = 0.f;  // their steps along x
  float t1a = 0.f, t1b = 0.f, t2a = 0.f, t2d = 0.f;  // and along y
  float wa = 0.f, wb = 0.f, wc = 0.f, wd = 0.f;      // 1 / depth at p, q, r, s
  std::int32_t id = 0;                               // (i << 16) | j in its grid
};

/// A sample on an edge shared by two triangles goes to both.
constexpr float kRasterEdge = -1e-4f;

/// A box wider or taller than this many sub-samples is drawn line by line over the part of
/// each line its triangles may cover (drawCellSpans), not over the whole box: a blade of
/// grass or a stone's flank seen from the side projects to a long thin triangle in a large box.
constexpr int kSpanWidth = 4;

/// The depth test: sub-sample k takes 1 / depth w and cell id where w is nearer than its own
/// and its level's grid is slot's (level == nullptr: every sub-sample drawn into is slot's,
/// GroundRaster::Grid::pure_first .. pure_end, and its level is not read). With branches: the
/// same in bit operations took the downward rig's frames 1.03 of their time, and the tilted
/// camera's the same.
[[gnu::always_inline]] inline void depthTest(NearestCell* nearest, const std::uint8_t* level, std::size_t k, float w,
                                             std::int32_t id, std::uint8_t slot) {
  if (w > nearest[k].w && (level == nullptr || level[k] == slot)) nearest[k] = {w, id};
}

/// Whether a sub-sample whose weights are l1a, l1b (of p and q in pqr) and l2a, l2d (of p and s
/// in prs) lies in one of the cell's triangles (pqr first), and its interpolated 1 / depth
/// there (*w).
inline bool insideCell(const CellSetup& c, float l1a, float l1b, float l2a, float l2d, float* w) {
  if (l1a >= kRasterEdge && l1b >= kRasterEdge && 1.f - l1a - l1b >= kRasterEdge) {
    *w = c.wc + l1a * (c.wa - c.wc) + l1b * (c.wb - c.wc);
    return true;
  }
  if (l2a >= kRasterEdge && l2d >= kRasterEdge && 1.f - l2a - l2d >= kRasterEdge) {
    *w = c.wc + l2a * (c.wa - c.wc) + l2d * (c.wd - c.wc);
    return true;
  }
  return false;
}

/// Where along a row (x: sub-samples from the box's first column) weights a + x sa and
/// b + x sb and the third, 1 - both, may all be >= kRasterEdge: [*lo, *hi] widened to hold it
/// (unchanged if nowhere).
inline void widenSpan(float a, float b, float sa, float sb, float* lo, float* hi) {
  float t_lo = -std::numeric_limits<float>::infinity(), t_hi = std::numeric_limits<float>::infinity();
  auto clip = [&](float v, float sv) {
    if (sv > 0.f) {
      t_lo = std::max(t_lo, (kRasterEdge - v) / sv);
    } else if (sv < 0.f) {
      t_hi = std::min(t_hi, (kRasterEdge - v) / sv);
    } else if (!(v >= kRasterEdge)) {
      t_lo = std::numeric_limits<float>::infinity();
    }
  };
  clip(a, sa);
  clip(b, sb);
  clip(1.f - a - b, -(sa + sb));
  if (!(t_lo <= t_hi)) return;
  *lo = std::min(*lo, t_lo);
  *hi = std::max(*hi, t_hi);
}

/// drawCellSpans' lines over a large box, along its longer side (u: x, or y for a tall box),
/// stepped along v: each line's weights at its first sub-sample, their steps along it, and the
/// sub-samples from one before to one after the span its triangles may cover (widenSpan). Shared
/// with the sixteen-lane drawing (ground_raster_cells16.cpp), so both take the same lines.
struct SpanLines {
  bool by_rows;
  int u1, v1;
  float su1a, su1b, su2a, su2d, sv1a, sv1b, sv2a, sv2d;
  explicit SpanLines(const CellSetup& c)
      : by_rows(c.x1 - c.x0 >= c.y1 - c.y0),
        u1(by_rows ? c.x1 - c.x0 : c.y1 - c.y0),
        v1(by_rows ? c.y1 - c.y0 : c.x1 - c.x0),
        su1a(by_rows ? c.s1a : c.t1a),
        su1b(by_rows ? c.s1b : c.t1b),
        su2a(by_rows ? c.s2a : c.t2a),
        su2d(by_rows ? c.s2d : c.t2d),
        sv1a(by_rows ? c.t1a : c.s1a),
        sv1b(by_rows ? c.t1b : c.s1b),
        sv2a(by_rows ? c.t2a : c.s2a),
        sv2d(by_rows ? c.t2d : c.s2d) {}
  /// Line v: its weights at u = 0 (a1, b1 of p and q in pqr, a2, d2 of p and s in prs) and its
  /// sub-samples [*ua, *ub]; false: its triangles cover none of it.
  bool line(const CellSetup& c, int v, float* a1, float* b1, float* a2, float* d2, int* ua, int* ub) const {
    const auto fv = static_cast<float>(v);
    *a1 = c.r1a + fv * sv1a;
    *b1 = c.r1b + fv * sv1b;
    *a2 = c.r2a + fv * sv2a;
    *d2 = c.r2d + fv * sv2d;
    float lo = std::numeric_limits<float>::infinity(), hi = -std::numeric_limits<float>::infinity();
    widenSpan(*a1, *b1, su1a, su1b, &lo, &hi);
    widenSpan(*a2, *d2, su2a, su2d, &lo, &hi);
    if (!(lo <= hi)) return false;
    // (Clamped to the box before the conversions: the span may be unbounded.)
    const float last = static_cast<float>(u1);
    *ua = static_cast<int>(std::max(0.f, std::min(last, lo - 1.f)));
    *ub = std::min(u1, static_cast<int>(std::max(0.f, std::min(last, hi + 1.f))) + 1);
    return true;
  }
};

/// drawCell for a large box, line by line (SpanLines), the weights evaluated at each
/// sub-sample (not summed along the line), with drawCell's test and 1 / depth. (The weights'
/// tolerance, kRasterEdge, is far above their rounding, so a sub-sample inside a triangle is
/// taken either way.)
inline void drawCellSpans(const CellSetup& c, const std::size_t* row_index, const std::size_t* col_index,
                          NearestCell* nearest, const std::uint8_t* level, std::uint8_t slot) {
  const SpanLines s(c);
  for (int v = 0; v <= s.v1; ++v) {
    float a1, b1, a2, d2;
    int ua, ub;
    if (!s.line(c, v, &a1, &b1, &a2, &d2, &ua, &ub)) continue;
    for (int u = ua; u <= ub; ++u) {
      const auto fu = static_cast<float>(u);
      const float l1a = a1 + fu * s.su1a, l1b = b1 + fu * s.su1b, l2a = a2 + fu * s.su2a, l2d = d2 + fu * s.su2d;
      float w;
      if (!insideCell(c, l1a, l1b, l2a, l2d, &w)) continue;
      const std::size_t k =
          s.by_rows ? row_index[c.y0 + v] + col_index[c.x0 + u] : row_index[c.y0 + u] + col_index[c.x0 + v];
      depthTest(nearest, level, k, w, c.id, slot);
    }
  }
}

/// Draws the cell: each sub-sample of its box inside one of its triangles whose interpolated
/// 1 / depth exceeds nearest[k]'s takes it, and the cell's id (and, with several grids, its grid's
/// slot). row_index[y] + col_index[x] is sub-sample (x, y)'s index k. A box wider or taller
/// than kSpanWidth goes to drawCellSpans.
inline void drawCell(const CellSetup& c, const std::size_t* row_index, const std::size_t* col_index,
                     NearestCell* nearest, const std::uint8_t* level, std::uint8_t slot) {
  if (c.x1 - c.x0 >= kSpanWidth || c.y1 - c.y0 >= kSpanWidth) {
    drawCellSpans(c, row_index, col_index, nearest, level, slot);
    return;
  }
  float r1a = c.r1a, r1b = c.r1b, r2a = c.r2a, r2d = c.r2d;
  for (int y = c.y0; y <= c.y1; ++y, r1a += c.t1a, r1b += c.t1b, r2a += c.t2a, r2d += c.t2d) {
    float l1a = r1a, l1b = r1b, l2a = r2a, l2d = r2d;
    const std::size_t row = row_index[y];
    for (int x = c.x0; x <= c.x1; ++x, l1a += c.s1a, l1b += c.s1b, l2a += c.s2a, l2d += c.s2d) {
      float w;
      if (!insideCell(c, l1a, l1b, l2a, l2d, &w)) continue;
      const std::size_t k = row + col_index[x];
      depthTest(nearest, level, k, w, c.id, slot);
    }
  }
}

}  // namespace agrivo::sim
