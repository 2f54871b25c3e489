// GroundRaster's lanes on x86-64 CPUs with AVX-512 (F, DQ and VL): build()'s cells sixteen at
// a time (drawCells16), its vertices eight at a time (projectRun), its cost estimate's cells
// sixteen at a time (boxRowSum16: the same partial sums as boxSamples one by one), and hits()
// eight rays at a time (hitPackets8: hitLanes<8>, ground_raster_hits_lanes.h, the same hits as
// one by one).
//
// Under a tilted camera each level is drawn where its cells are finer than the footprint, so
// most cells are smaller than a sub-sample: their boxes hold no sub-sample, one, or two.
// drawCells16 sets up sixteen consecutive cells of a grid row in the lanes of 16-vectors of
// floats (setUpCells' operations, in its order), and draws each cell whose box holds at most
// 2 x 2 sub-samples there too: drawCell's weights at those sub-samples (the first one's plus
// the steps drawCell adds), its test and its 1 / depth, in the same operations. Only the depth
// test and the stores go lane by lane, in the cells' order, as drawCell would make them; a
// cell with a larger box is drawn by drawCell. So the same cells as one by one, to the bit.
// projectRun projects a run of a grid column's vertices (a pinhole camera) in 8-vectors of
// doubles, with build()'s operations in its order: the same floats. sampleLevels16 finds the
// sub-samples' levels (setSampleGrids) sixteen at a time, in the same float operations.
//
// Fused multiply-adds are off in this file (as in terrain_packets8.cpp), so each product is
// rounded as in the one-by-one code.

#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/ground_raster.h"
#include "agrivo/sim/raster_cells.h"

namespace agrivo::sim {

#if defined(__x86_64__)

#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2,avx512f,avx512dq,avx512vl")
#pragma GCC optimize("fp-contract=off")

}  // namespace agrivo::sim

#include <immintrin.h>

#include "agrivo/sim/packet_math.h"
#include "agrivo/sim/packet_math8.h"
#include "agrivo/sim/ground_raster_hits_lanes.h"

namespace agrivo::sim {

int GroundRaster::hitPackets8(const std::size_t* samples, const Eigen::Vector3d* dirs,
                              const double* footprint_angles, const double* t_ends, int count,
                              Terrain::Sampler::SurfaceHit* out, int* left) const {
  return hitLanes<8>(samples, dirs, footprint_angles, t_ends, count, out, left);
}

namespace {

typedef float F16 __attribute__((vector_size(64)));
typedef std::int32_t J16 __attribute__((vector_size(64)));
typedef float F8h __attribute__((vector_size(32)));
typedef std::int32_t J8h __attribute__((vector_size(32)));
typedef double D8h __attribute__((vector_size(64)));
typedef std::int64_t I8h __attribute__((vector_size(64)));

inline F16 splat16(float x) { return F16{} + x; }
inline F16 load16(const float* p) {
  F16 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
// Lane k's sign bit at bit k (a mask's lanes are all ones or all zeros).
inline unsigned laneBits(J16 m) { return static_cast<unsigned>(_mm512_movepi32_mask(reinterpret_cast<__m512i>(m))); }
inline F8h lowHalf(F16 v) { return __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7); }
inline F8h highHalf(F16 v) { return __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15); }

}  // namespace

}  // namespace agrivo::sim

#include "agrivo/sim/raster_cells_lanes.h"

namespace agrivo::sim {

bool GroundRaster::sixteenLanesAvailable() { return Terrain::Sampler::eightLanesAvailable(); }

namespace {

// drawCellSpans (raster_cells.h) with each line's sub-samples sixteen at a time: the weights at
// each (a + u su, as drawCellSpans computes them), insideCell's test (pqr first) and 1 / depth
// in the lanes, without its branches; the depth test and the stores lane by lane, in u's
// order. So the same depths and cells.
void drawCellSpans16(const CellSetup& c, const std::size_t* row_index, const std::size_t* col_index, NearestCell* nearest,
                     const std::uint8_t* level, std::uint8_t slot) {
  const SpanLines s(c);
  const F16 lane = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  const F16 edge = splat16(kRasterEdge), one = splat16(1.f);
  const F16 wc = splat16(c.wc), da = splat16(c.wa - c.wc), db = splat16(c.wb - c.wc), dd = splat16(c.wd - c.wc);
  for (int v = 0; v <= s.v1; ++v) {
    float a1, b1, a2, d2;
    int ua, ub;
    if (!s.line(c, v, &a1, &b1, &a2, &d2, &ua, &ub)) continue;
    const std::size_t line = s.by_rows ? row_index[c.y0 + v] : col_index[c.x0 + v];
    for (int u0 = ua; u0 <= ub; u0 += 16) {
      const F16 fu = static_cast<float>(u0) + lane;  // (exact: small integers)
      const F16 l1a = a1 + fu * s.su1a, l1b = b1 + fu * s.su1b, l2a = a2 + fu * s.su2a, l2d = d2 + fu * s.su2d;
      const J16 in1 = (l1a >= edge) & (l1b >= edge) & (one - l1a - l1b >= edge);
      const J16 in2 = (l2a >= edge) & (l2d >= edge) & (one - l2a - l2d >= edge);
      const F16 w1 = wc + l1a * da + l1b * db, w2 = wc + l2a * da + l2d * dd;
      const F16 w = in1 ? w1 : w2;
      const unsigned count = static_cast<unsigned>(ub - u0 + 1);
      unsigned inside = laneBits(in1 | in2) & (count >= 16 ? 0xFFFFu : (1u << count) - 1u);
      for (; inside != 0; inside &= inside - 1) {
        const int l = __builtin_ctz(inside);
        const int u = u0 + l;
        const std::size_t k = s.by_rows ? line + col_index[c.x0 + u] : row_index[c.y0 + u] + line;
        depthTest(nearest, level, k, w[l], c.id, slot);
      }
    }
  }
}

// drawCell's loop over a box of at most 4 x 4 sub-samples in the lanes of one 16-vector (lane
// 4 y + x): its weights at each sub-sample as drawCell adds them up (each row's start by the
// steps along y, then along the row by the steps along x), insideCell's test and 1 / depth;
// the depth test and the stores lane by lane in drawCell's order (row by row). So the same
// depths and cells as drawCell.
void drawBox16(const CellSetup& c, const std::size_t* row_index, const std::size_t* col_index, NearestCell* nearest,
               const std::uint8_t* level, std::uint8_t slot) {
  // Each weight at the 4 x 4 sub-samples from (x0, y0), lane 4 y + x.
  auto weights = [](float r, float t, float step) {
    const float r1 = r + t, r2 = r1 + t, r3 = r2 + t;
    const F4 c0 = {r, r1, r2, r3};  // x = 0 of rows 0 .. 3
    const F4 c1 = c0 + step, c2 = c1 + step, c3 = c2 + step;
    const F8h lo = __builtin_shufflevector(c0, c1, 0, 4, 1, 5, 2, 6, 3, 7);  // x 0, 1 of rows 0 .. 3
    const F8h hi = __builtin_shufflevector(c2, c3, 0, 4, 1, 5, 2, 6, 3, 7);  // x 2, 3
    return __builtin_shufflevector(lo, hi, 0, 1, 8, 9, 2, 3, 10, 11, 4, 5, 12, 13, 6, 7, 14, 15);
  };
  const F16 l1a = weights(c.r1a, c.t1a, c.s1a), l1b = weights(c.r1b, c.t1b, c.s1b);
  const F16 l2a = weights(c.r2a, c.t2a, c.s2a), l2d = weights(c.r2d, c.t2d, c.s2d);
  const F16 edge = splat16(kRasterEdge), one = splat16(1.f);
  const F16 wc = splat16(c.wc);
  const J16 in1 = (l1a >= edge) & (l1b >= edge) & (one - l1a - l1b >= edge);
  const J16 in2 = (l2a >= edge) & (l2d >= edge) & (one - l2a - l2d >= edge);
  const F16 w1 = wc + l1a * splat16(c.wa - c.wc) + l1b * splat16(c.wb - c.wc);
  const F16 w2 = wc + l2a * splat16(c.wa - c.wc) + l2d * splat16(c.wd - c.wc);
  const F16 w = in1 ? w1 : w2;
  // The box's lanes: x <= x1 - x0 and y <= y1 - y0.
  const J16 lane = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  const J16 in_box = ((lane & 3) <= c.x1 - c.x0) & ((lane >> 2) <= c.y1 - c.y0);
  for (unsigned inside = laneBits((in1 | in2) & in_box); inside != 0; inside &= inside - 1) {
    const int l = __builtin_ctz(inside);
    const std::size_t k = row_index[c.y0 + (l >> 2)] + col_index[c.x0 + (l & 3)];
    depthTest(nearest, level, k, w[l], c.id, slot);
  }
}

}  // namespace

void GroundRaster::drawCells16(const Grid& g, int ai, int aj, int W2, const std::size_t* row_index,
                               const std::size_t* col_index, const std::uint8_t* levels, std::uint8_t slot) {
  const auto nj = static_cast<std::size_t>(g.nj);
  const std::size_t q00 = g.base + static_cast<std::size_t>(ai) * nj + static_cast<std::size_t>(aj);
  // The diagonal of each cell, as setUpCells tests it (in doubles).
  J16 along_ac = J16{} - 1;
  if (options_.conservative_diagonal) {
    const float* h = heights_.data();
    const F16 h00 = load16(h + q00), h10 = load16(h + q00 + nj), h01 = load16(h + q00 + 1),
              h11 = load16(h + q00 + nj + 1);
    auto ge = [](F8h a, F8h b, F8h c, F8h d) {
      const I8h m = (__builtin_convertvector(a, D8h) - __builtin_convertvector(b, D8h)) -
                        (__builtin_convertvector(c, D8h) - __builtin_convertvector(d, D8h)) >=
                    D8h{};
      return __builtin_convertvector(m, J8h);
    };
    const J8h lo = ge(lowHalf(h00), lowHalf(h10), lowHalf(h01), lowHalf(h11));
    const J8h hi = ge(highHalf(h00), highHalf(h10), highHalf(h01), highHalf(h11));
    along_ac = __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  }
  CellLanes<F16, J16> c;
  if (!setUpCellLanes(pu_.data(), pv_.data(), pw_.data(), q00, nj, along_ac, W2, g.y_first, g.y_end,
                      options_.cull_back_faces, &c))
    return;
  const J16 draw = c.draw, x0 = c.x0, x1 = c.x1, y0 = c.y0, y1 = c.y1;
  const F16 r1a = c.r1a, r1b = c.r1b, r2a = c.r2a, r2d = c.r2d, s1a = c.s1a, s1b = c.s1b, s2a = c.s2a,
            s2d = c.s2d, t1a = c.t1a, t1b = c.t1b, t2a = c.t2a, t2d = c.t2d, wa = c.wa, wb = c.wb, wc = c.wc,
            wd = c.wd;
  const F16 one = splat16(1.f);
  // The cells whose box holds at most 2 x 2 sub-samples: drawCell's weights at each of them
  // ((x0, y0), then x0 + 1, then the next row, as its loops add the steps), its test and its
  // 1 / depth.
  const J16 small = draw & (x1 - x0 <= 1) & (y1 - y0 <= 1);
  const F16 edge = splat16(kRasterEdge);
  F16 w_at[4];
  unsigned take[4];
  {
    const J16 wide = x1 > x0, tall = y1 > y0;
    const F16 r1a_y = r1a + t1a, r1b_y = r1b + t1b, r2a_y = r2a + t2a, r2d_y = r2d + t2d;
    const F16 l1a[4] = {r1a, r1a + s1a, r1a_y, r1a_y + s1a};
    const F16 l1b[4] = {r1b, r1b + s1b, r1b_y, r1b_y + s1b};
    const F16 l2a[4] = {r2a, r2a + s2a, r2a_y, r2a_y + s2a};
    const F16 l2d[4] = {r2d, r2d + s2d, r2d_y, r2d_y + s2d};
    const J16 valid[4] = {small, small & wide, small & tall, small & wide & tall};
    for (int p = 0; p < 4; ++p) {
      const J16 in1 = (l1a[p] >= edge) & (l1b[p] >= edge) & (one - l1a[p] - l1b[p] >= edge);
      const J16 in2 = (l2a[p] >= edge) & (l2d[p] >= edge) & (one - l2a[p] - l2d[p] >= edge);
      const F16 w1 = wc + l1a[p] * (wa - wc) + l1b[p] * (wb - wc);
      const F16 w2 = wc + l2a[p] * (wa - wc) + l2d[p] * (wd - wc);
      w_at[p] = in1 ? w1 : w2;
      take[p] = laneBits(valid[p] & (in1 | in2));
    }
  }
  const unsigned big = laneBits(draw & ~small);
  // Whether all the boxes lie in rows whose every sub-sample is this grid's: then no level is
  // read (most of a grid's rows; a level's first and last rows share their pixels with the
  // next level's, or the sky's).
  // (y0 - pure_first and pure_end - 1 - y1 both >= 0 in every lane drawn: their OR's sign.)
  const J16 outside = draw & ((y0 - g.pure_first) | (g.pure_end - 1 - y1));
  if (laneBits(outside) == 0) levels = nullptr;
  NearestCell* nearest = nearest_.data();
  // Lane by lane, in the cells' order: the depth test and the stores.
  for (unsigned todo = big | take[0] | take[1] | take[2] | take[3]; todo != 0; todo &= todo - 1) {
    const int l = __builtin_ctz(todo);
    const auto id = static_cast<std::int32_t>((ai << 16) | (aj + l));
    if (big >> l & 1u) {
      const CellSetup cs = cellOfLane(c, l, id);
      if (cs.x1 - cs.x0 >= kSpanWidth || cs.y1 - cs.y0 >= kSpanWidth)
        drawCellSpans16(cs, row_index, col_index, nearest, levels, slot);
      else
        drawBox16(cs, row_index, col_index, nearest, levels, slot);
      continue;
    }
    const int x = x0[l], y = y0[l];
    unsigned at = (take[0] >> l & 1u) | (take[1] >> l & 1u) << 1 | (take[2] >> l & 1u) << 2 | (take[3] >> l & 1u) << 3;
    for (; at != 0; at &= at - 1) {
      const int p = __builtin_ctz(at);
      const std::size_t k = row_index[static_cast<std::size_t>(y + (p >> 1))] + col_index[static_cast<std::size_t>(x + (p & 1))];
      depthTest(nearest, levels, k, w_at[p][l], id, slot);
    }
  }
}

int GroundRaster::boxRowSum16(const float* u, const float* v, std::size_t nj, float last_x, float last_y,
                              float* part) {
  const std::size_t count = nj - 1;  // (the row's cells)
  const F16 zero = splat16(0.f), one = splat16(1.f), lx = splat16(last_x), ly = splat16(last_y);
  F16 acc = load16(part);
  std::size_t j = 0;
  for (; j + 16 <= count; j += 16) {
    const F16 u00 = load16(u + j), u01 = load16(u + j + 1), u10 = load16(u + j + nj), u11 = load16(u + j + nj + 1);
    const F16 v00 = load16(v + j), v01 = load16(v + j + 1), v10 = load16(v + j + nj), v11 = load16(v + j + nj + 1);
    // boxSamples' operations lane by lane (std::min(a, b) is b < a ? b : a, std::max a < b ? b : a).
    const F16 any_nan = u00 + u01 + u10 + u11;
    auto mn = [](F16 a, F16 b) { return b < a ? b : a; };
    auto mx = [](F16 a, F16 b) { return a < b ? b : a; };
    const F16 lo_x = mn(mn(u00, u01), mn(u10, u11)), hi_x = mx(mx(u00, u01), mx(u10, u11));
    const F16 lo_y = mn(mn(v00, v01), mn(v10, v11)), hi_y = mx(mx(v00, v01), mx(v10, v11));
    const F16 w = mn(hi_x, lx) - mx(lo_x, zero) + one;
    const F16 h = mn(hi_y, ly) - mx(lo_y, zero) + one;
    const J16 counted = (any_nan == any_nan) & (w > zero) & (h > zero);
    acc = counted ? acc + w * h : acc;
  }
  std::memcpy(part, &acc, sizeof acc);
  return static_cast<int>(j);
}

void GroundRaster::projectRun(const float* heights, int count, double j0, double texel, const double* p_i,
                              const double* col1, const double* col2, double fx, double fy, double cx, double cy,
                              int ss, float* h_out, float* u_out, float* v_out, float* w_out) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const D8h lane = {0, 1, 2, 3, 4, 5, 6, 7};
  const double ssd = static_cast<double>(ss);
  int j = 0;
  for (; j + 8 <= count; j += 8) {
    F8 hf;
    std::memcpy(&hf, heights + j, sizeof hf);
    std::memcpy(h_out + j, &hf, sizeof hf);
    const D8h h = __builtin_convertvector(hf, D8h);
    // (static_cast<double>(j) + 0.5) * texel, then p_i + col1 * that + col2 * h, as build().
    const D8h s = ((j0 + static_cast<double>(j)) + lane + 0.5) * texel;
    const D8h px = (p_i[0] + col1[0] * s) + col2[0] * h;
    const D8h py = (p_i[1] + col1[1] * s) + col2[1] * h;
    const D8h pz = (p_i[2] + col1[2] * s) + col2[2] * h;
    const I8h front = pz > D8h{};
    const D8h iz = 1.0 / pz;
    const D8h u = fx * (px * iz) + cx, v = fy * (py * iz) + cy;
    const F8 fu = __builtin_convertvector((u + 0.5) * ssd - 0.5, F8);
    const F8 fv = __builtin_convertvector((v + 0.5) * ssd - 0.5, F8);
    const F8 fw = __builtin_convertvector(iz, F8);
    const J8h front32 = __builtin_convertvector(front, J8h);
    const F8 nan8 = F8{} + nan;
    const F8 ou = front32 ? fu : nan8;
    std::memcpy(u_out + j, &ou, sizeof ou);
    std::memcpy(v_out + j, &fv, sizeof fv);
    std::memcpy(w_out + j, &fw, sizeof fw);
  }
  for (; j < count; ++j) {
    const float hf = heights[j];
    h_out[j] = hf;
    const auto h = static_cast<double>(hf);
    const double s = ((j0 + static_cast<double>(j)) + 0.5) * texel;
    const double pz = (p_i[2] + col1[2] * s) + col2[2] * h;
    if (!(pz > 0.0)) {
      u_out[j] = nan;
      continue;
    }
    const double px = (p_i[0] + col1[0] * s) + col2[0] * h;
    const double py = (p_i[1] + col1[1] * s) + col2[1] * h;
    const double iz = 1.0 / pz;
    u_out[j] = static_cast<float>((fx * (px * iz) + cx + 0.5) * ssd - 0.5);
    v_out[j] = static_cast<float>((fy * (py * iz) + cy + 0.5) * ssd - 0.5);
    w_out[j] = static_cast<float>(iz);
  }
}

void GroundRaster::sampleLevels16(const SampleLevels& in, const float* rays, const float* pixel_angle,
                                  std::size_t count, std::uint8_t* out, int* lo, int* hi) {
  // setSampleGrids' operations in the lanes, in their order: the same levels and grids (in
  // GCC's vector operations: its intrinsics with unset lanes draw GCC 12's warnings).
  typedef std::uint32_t U16 __attribute__((vector_size(64)));
  typedef std::uint8_t B16 __attribute__((vector_size(16)));
  J16 pick01[3], pick2[3];
  for (int c = 0; c < 3; ++c)
    for (int l = 0; l < 16; ++l) {
      const int i = 3 * l + c;
      pick01[c][l] = i < 32 ? i : 0;
      pick2[c][l] = i < 32 ? l : 16 + (i - 32);
    }
  J16 table_lo, table_hi;
  for (int l = 0; l < 16; ++l) {
    table_lo[l] = in.grid_of_level[l];
    table_hi[l] = in.grid_of_level[16 + l];
  }
  const F16 c = splat16(in.c), r20 = splat16(in.r20), r21 = splat16(in.r21), r22 = splat16(in.r22);
  const F16 floor_down = splat16(1e-3f), descends_at = splat16(1e-12f);
  const J16 last = J16{} + in.last, zero = J16{}, none = J16{} + kNoGrid;
  J16 lo_l = J16{} + *lo, hi_l = J16{} + *hi;
  for (std::size_t k = 0; k < count; k += 16) {
    // The sixteen rays' x, y, z out of their 48 floats: element 3 l + c of (a0, a1, a2), from
    // a0 and a1 where it lies in them, then from a2.
    const F16 a0 = load16(rays + 3 * k), a1 = load16(rays + 3 * k + 16), a2 = load16(rays + 3 * k + 32);
    const F16 x = __builtin_shuffle(__builtin_shuffle(a0, a1, pick01[0]), a2, pick2[0]);
    const F16 y = __builtin_shuffle(__builtin_shuffle(a0, a1, pick01[1]), a2, pick2[1]);
    const F16 z = __builtin_shuffle(__builtin_shuffle(a0, a1, pick01[2]), a2, pick2[2]);
    F4 a4;
    std::memcpy(&a4, pixel_angle + k / 4, sizeof a4);
    const F16 angle = __builtin_shufflevector(a4, a4, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3);
    const F16 ca = c * angle;
    const F16 down = -(r20 * x + r21 * y + r22 * z);
    const F16 q = ca * ca / (down * down * (down < floor_down ? floor_down : down));
    const J16 e = (J16)((U16)q >> 23) - 127;
    const J16 half = e >> 1;
    const J16 l = half < zero ? zero : (last < half ? last : half);
    const J16 descends = down > descends_at;
    const J16 grid = __builtin_shuffle(table_lo, table_hi, l);
    const B16 id = __builtin_convertvector(descends ? grid : none, B16);
    std::memcpy(out + k, &id, sizeof id);
    lo_l = descends & (l < lo_l) ? l : lo_l;
    hi_l = descends & (hi_l < l) ? l : hi_l;
  }
  for (int i = 0; i < 16; ++i) {
    *lo = lo_l[i] < *lo ? static_cast<int>(lo_l[i]) : *lo;
    *hi = *hi < hi_l[i] ? static_cast<int>(hi_l[i]) : *hi;
  }
}

#pragma GCC pop_options

#else  // not x86-64: build() sets its cells up one by one, and projects them so

bool GroundRaster::sixteenLanesAvailable() { return false; }
void GroundRaster::drawCells16(const Grid&, int, int, int, const std::size_t*, const std::size_t*,
                               const std::uint8_t*, std::uint8_t) {}
void GroundRaster::sampleLevels16(const SampleLevels&, const float*, const float*, std::size_t, std::uint8_t*, int*,
                                  int*) {}
void GroundRaster::projectRun(const float*, int, double, double, const double*, const double*, const double*, double,
                              double, double, double, int, float*, float*, float*, float*) {}
int GroundRaster::boxRowSum16(const float*, const float*, std::size_t, float, float, float*) { return 0; }
int GroundRaster::hitPackets8(const std::size_t* samples, const Eigen::Vector3d* dirs,
                              const double* footprint_angles, const double* t_ends, int count,
                              Terrain::Sampler::SurfaceHit* out, int* left) const {
  return hitEach(samples, dirs, footprint_angles, t_ends, count, out, left);
}

#endif

}  // namespace agrivo::sim
