// GroundRaster's lanes on x86-64 CPUs with AVX-512 (F, DQ and VL): build()'s cells sixteen at
// a time (drawCells16), its vertices eight at a time (projectRun), and hits() eight rays at a
// time (hitPackets8: hitLanes<8>, ground_raster_hits_lanes.h, the same hits as one by one).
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
// doubles, with build()'s operations in its order: the same floats.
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
// std::min(a, b) and std::max(a, b), lane by lane (the same operand returned on ties and NaN).
inline F16 vmin16(F16 a, F16 b) { return b < a ? b : a; }
inline F16 vmax16(F16 a, F16 b) { return a < b ? b : a; }
// Lane k's sign bit at bit k (a mask's lanes are all ones or all zeros).
inline unsigned bits16(J16 m) { return static_cast<unsigned>(_mm512_movepi32_mask(reinterpret_cast<__m512i>(m))); }
inline F8h lowHalf(F16 v) { return __builtin_shufflevector(v, v, 0, 1, 2, 3, 4, 5, 6, 7); }
inline F8h highHalf(F16 v) { return __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15); }

}  // namespace

bool GroundRaster::sixteenLanesAvailable() { return Terrain::Sampler::eightLanesAvailable(); }

void GroundRaster::drawCells16(const Grid& g, int ai, int aj, int W2, int H2, const std::size_t* row_index,
                               const std::size_t* col_index, std::uint8_t* levels, std::uint8_t slot) {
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
  auto corners = [&](const std::vector<float>& v, F16* p, F16* q, F16* r, F16* s) {
    const F16 v00 = load16(v.data() + q00), v10 = load16(v.data() + q00 + nj);
    const F16 v11 = load16(v.data() + q00 + nj + 1), v01 = load16(v.data() + q00 + 1);
    *p = along_ac ? v00 : v10;
    *q = along_ac ? v10 : v11;
    *r = along_ac ? v11 : v01;
    *s = along_ac ? v01 : v00;
  };
  F16 ax, bx, cx, dx, ay, by, cy, dy;
  corners(pu_, &ax, &bx, &cx, &dx);
  corners(pv_, &ay, &by, &cy, &dy);
  const F16 zero = splat16(0.f), one = splat16(1.f), last_x = splat16(static_cast<float>(W2 - 1)),
            last_y = splat16(static_cast<float>(H2 - 1));
  const F16 lo_x = vmin16(vmin16(ax, bx), vmin16(cx, dx)), hi_x = vmax16(vmax16(ax, bx), vmax16(cx, dx));
  const F16 lo_y = vmin16(vmin16(ay, by), vmin16(cy, dy)), hi_y = vmax16(vmax16(ay, by), vmax16(cy, dy));
  J16 draw = (hi_x >= zero) & (lo_x <= last_x) & (hi_y >= zero) & (lo_y <= last_y);
  if (bits16(draw) == 0) return;
  const F16 area1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
  const F16 area2 = (cx - ax) * (dy - ay) - (cy - ay) * (dx - ax);
  const J16 abs_mask = J16{} + 0x7FFFFFFF;
  const J16 ok1 = (F16)((J16)area1 & abs_mask) > splat16(1e-12f), ok2 = (F16)((J16)area2 & abs_mask) > splat16(1e-12f);
  draw &= ok1 | ok2;
  const F16 pad_x = splat16(1e-3f) * (one + (hi_x - lo_x)), pad_y = splat16(1e-3f) * (one + (hi_y - lo_y));
  const F16 lx_raw = lo_x - pad_x, ly_raw = lo_y - pad_y;
  const F16 lx = zero < lx_raw ? lx_raw : zero, ly = zero < ly_raw ? ly_raw : zero;
  // (The lanes not drawn may hold NaN here: their conversions are not used.)
  const J16 lxi = __builtin_convertvector(lx, J16), lyi = __builtin_convertvector(ly, J16);
  const J16 x0 = lxi + (__builtin_convertvector(lxi, F16) < lx ? 1 : 0);
  const J16 y0 = lyi + (__builtin_convertvector(lyi, F16) < ly ? 1 : 0);
  const F16 hx = hi_x + pad_x, hy = hi_y + pad_y;
  const J16 x1 = __builtin_convertvector(last_x < hx ? last_x : hx, J16);
  const J16 y1 = __builtin_convertvector(last_y < hy ? last_y : hy, J16);
  draw &= (x0 <= x1) & (y0 <= y1);
  if (bits16(draw) == 0) return;
  F16 wa, wb, wc, wd;
  corners(pw_, &wa, &wb, &wc, &wd);
  const F16 i1 = ok1 ? one / area1 : zero, i2 = ok2 ? one / area2 : zero;
  const F16 s1a = (by - cy) * i1, s1b = (cy - ay) * i1, s2a = (cy - dy) * i2, s2d = (ay - cy) * i2;
  const F16 t1a = (cx - bx) * i1, t1b = (ax - cx) * i1, t2a = (dx - cx) * i2, t2d = (cx - ax) * i2;
  const F16 fx = __builtin_convertvector(x0, F16), fy0 = __builtin_convertvector(y0, F16);
  const F16 minus_one = splat16(-1.f);
  const F16 r1a = ok1 ? ((bx - fx) * (cy - fy0) - (by - fy0) * (cx - fx)) * i1 : minus_one;
  const F16 r1b = ok1 ? ((cx - fx) * (ay - fy0) - (cy - fy0) * (ax - fx)) * i1 : minus_one;
  const F16 r2a = ok2 ? ((cx - fx) * (dy - fy0) - (cy - fy0) * (dx - fx)) * i2 : minus_one;
  const F16 r2d = ok2 ? ((ax - fx) * (cy - fy0) - (ay - fy0) * (cx - fx)) * i2 : minus_one;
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
      take[p] = bits16(valid[p] & (in1 | in2));
    }
  }
  const unsigned big = bits16(draw & ~small);
  float* depth = depth_.data();
  std::int32_t* cell = cell_.data();
  // Lane by lane, in the cells' order: the depth test and the stores.
  for (unsigned todo = big | take[0] | take[1] | take[2] | take[3]; todo != 0; todo &= todo - 1) {
    const int l = __builtin_ctz(todo);
    const auto id = static_cast<std::int32_t>((ai << 16) | (aj + l));
    if (big >> l & 1u) {
      CellSetup c;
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
      c.id = id;
      drawCell(c, row_index, col_index, depth, cell, levels, slot);
      continue;
    }
    const int x = x0[l], y = y0[l];
    unsigned at = (take[0] >> l & 1u) | (take[1] >> l & 1u) << 1 | (take[2] >> l & 1u) << 2 | (take[3] >> l & 1u) << 3;
    for (; at != 0; at &= at - 1) {
      const int p = __builtin_ctz(at);
      const std::size_t k = row_index[static_cast<std::size_t>(y + (p >> 1))] + col_index[static_cast<std::size_t>(x + (p & 1))];
      const float w = w_at[p][l];
      // (Without a branch: whether a cell is in front is not predictable.)
      const float old = depth[k];
      const bool front = w > old;
      depth[k] = front ? w : old;
      cell[k] = front ? id : cell[k];
      if (levels) levels[k] = front ? slot : levels[k];
    }
  }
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

#pragma GCC pop_options

#else  // not x86-64: build() sets its cells up one by one, and projects them so

bool GroundRaster::sixteenLanesAvailable() { return false; }
void GroundRaster::drawCells16(const Grid&, int, int, int, int, const std::size_t*, const std::size_t*, std::uint8_t*,
                               std::uint8_t) {}
void GroundRaster::projectRun(const float*, int, double, double, const double*, const double*, const double*, double,
                              double, double, double, int, float*, float*, float*, float*) {}
int GroundRaster::hitPackets8(const std::size_t* samples, const Eigen::Vector3d* dirs,
                              const double* footprint_angles, const double* t_ends, int count,
                              Terrain::Sampler::SurfaceHit* out, int* left) const {
  return hitEach(samples, dirs, footprint_angles, t_ends, count, out, left);
}

#endif

}  // namespace agrivo::sim
