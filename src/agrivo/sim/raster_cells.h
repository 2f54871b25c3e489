#pragma once
// One bilinear cell of GroundRaster::build drawn into the sub-samples (step 3 of
// ground_raster.h): what a cell's two triangles need to be drawn (CellSetup, from its corners'
// projections), and the drawing itself (drawCell), shared by build()'s cell loop and its
// eight-lane set-up (ground_raster_packets.cpp). Internal to the simulator.

#include <cstddef>
#include <cstdint>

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

/// Draws the cell: each sub-sample of its box inside one of its triangles whose interpolated
/// 1 / depth exceeds depth[k] takes it, and the cell's id (and, with several grids, its grid's
/// slot). row_index[y] + col_index[x] is sub-sample (x, y)'s index k.
inline void drawCell(const CellSetup& c, const std::size_t* row_index, const std::size_t* col_index,
                     float* depth, std::int32_t* cell, std::uint8_t* level, std::uint8_t slot) {
  float r1a = c.r1a, r1b = c.r1b, r2a = c.r2a, r2d = c.r2d;
  for (int y = c.y0; y <= c.y1; ++y, r1a += c.t1a, r1b += c.t1b, r2a += c.t2a, r2d += c.t2d) {
    float l1a = r1a, l1b = r1b, l2a = r2a, l2d = r2d;
    const std::size_t row = row_index[y];
    for (int x = c.x0; x <= c.x1; ++x, l1a += c.s1a, l1b += c.s1b, l2a += c.s2a, l2d += c.s2d) {
      float w;
      if (l1a >= kRasterEdge && l1b >= kRasterEdge && 1.f - l1a - l1b >= kRasterEdge)
        w = c.wc + l1a * (c.wa - c.wc) + l1b * (c.wb - c.wc);
      else if (l2a >= kRasterEdge && l2d >= kRasterEdge && 1.f - l2a - l2d >= kRasterEdge)
        w = c.wc + l2a * (c.wa - c.wc) + l2d * (c.wd - c.wc);
      else
        continue;
      const std::size_t k = row + col_index[x];
      if (!(w > depth[k])) continue;
      depth[k] = w;
      cell[k] = c.id;
      if (level) level[k] = slot;
    }
  }
}

}  // namespace agrivo::sim
