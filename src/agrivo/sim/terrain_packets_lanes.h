#pragma once
// The lane march of Terrain::Sampler::marchPackets (see terrain.h and terrain_packets.cpp),
// written once for any lane count L: Terrain::Sampler::marchLanes<L>. terrain_packets.cpp
// instantiates it with 4 lanes (AVX2), terrain_packets8.cpp with 8 (AVX-512): each lane does
// the one-by-one march's operations in the same order, on the same values, at either width.
//
// Include it only from those two files, inside their `#pragma GCC target` regions, after
// packet_math.h (and packet_math8.h for 8 lanes). Its names have internal linkage but for the
// member template, which each of the two defines for its own L only.

namespace agrivo::sim {
namespace {

constexpr int kBlock = Terrain::kBlock;
static_assert((kBlock & (kBlock - 1)) == 0, "blocks of a power of two cells");

// Four SurfaceHit()s ({t = -1, dzdx = 0, dzdy = 0} each) by three stores.
inline void clearHits4(Terrain::Sampler::SurfaceHit* out) {
  const D4 r0 = {-1.0, 0.0, 0.0, -1.0}, r1 = {0.0, 0.0, -1.0, 0.0}, r2 = {0.0, -1.0, 0.0, 0.0};
  char* p = reinterpret_cast<char*>(out);
  std::memcpy(p, &r0, sizeof r0);
  std::memcpy(p + sizeof r0, &r1, sizeof r1);
  std::memcpy(p + 2 * sizeof r0, &r2, sizeof r2);
}
// L SurfaceHit()s.
template <int L>
inline void clearHits(Terrain::Sampler::SurfaceHit* out) {
  for (int k = 0; k < L; k += 4) clearHits4(out + k);
}

// One packet's march: its lanes' rays and the march's state of each (see marchPackets).
template <class V>
struct Packet {
  using D = typename V::D;
  using I = typename V::I;
  int base;  // its first ray
  const float* h;
  const float* bm;
  double px0, py0, inv;
  D dz, du, dw, inv_dz, te, inv_du, inv_dw, step_x, step_y, inf_x, inf_y, nudge, t_level_up;
  D si, sj, up_xd, up_yd, dtbx, dtby;
  D t, bx, by, tbx, tby, ci, cj, ta, tx, ty, t_leave;
  I active, in_cells;
};

}  // namespace

template <int L>
int Terrain::Sampler::marchLanes(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count,
                                 const double* t0s, const double* t1s, const double* pixel_angles,
                                 SurfaceHit* hits, int* left, double* left_t0) {
  using V = Lanes<L>;
  using D = typename V::D;
  using I = typename V::I;
  using F = typename V::F;
  using J = typename V::J;
  const double oz = o.z();
  const double max_h = terrain_.max_h_, min_h = terrain_.min_h_;
  const bool one_level = terrain_.oneLevelPerRay(oz);  // (as the march's t_level)
  const double level_h = terrain_.levelHeight();
  const int n = terrain_.options_.tile_texels;
  const std::int64_t stride = n + 1;
  const int levels = terrain_.options_.levels;
  const D zero = V::splat(0.0), inf = V::splat(kInf);
  int n_left = 0;
  const int full = count - count % L;
  const D block = V::splat(kBlock);
  const D stride_d = V::splat(static_cast<double>(stride)), nb_d = V::splat(n / kBlock);
  const D last_block = V::splat(n / kBlock - 1), last_cell = V::splat(kBlock - 1);
  // Hands ray `ray` to the one-by-one march, from t0 on.
  auto handOff = [&](int ray, double t0) {
    left[n_left] = ray;
    left_t0[n_left] = t0;
    ++n_left;
  };
  // Moves the lanes of `go` from their block into the next one along them, which they enter
  // at t_exit (the march's nextBlock): a lane whose range ends there met nothing; one that
  // would enter another tile or look at its level again goes on in the one-by-one march.
  auto nextBlock = [&](Packet<V>& q, I go, D t_exit) {
    q.active &= ~go | (t_exit < q.te);
    go &= t_exit < q.te;
    q.t = go ? t_exit : q.t;
    const I along_x = q.tbx <= q.tby;
    const I move_x = go & along_x, move_y = go & ~along_x;
    q.bx = move_x ? q.bx + q.si : q.bx;
    q.by = move_y ? q.by + q.sj : q.by;
    q.tbx = move_x ? q.tbx + q.dtbx : q.tbx;
    q.tby = move_y ? q.tby + q.dtby : q.tby;
    const I out = (q.bx < zero) | (q.bx > last_block) | (q.by < zero) | (q.by > last_block);
    const I leave = go & (out | ~(t_exit < q.t_level_up));
    if (V::any(leave)) {
      for (int k = 0; k < L; ++k)
        if (leave[k]) handOff(q.base + k, t_exit[k] + q.nudge[k]);
      q.active &= ~leave;
    }
  };
  // One step of a packet: each lane walking blocks goes into the cells of a block that may
  // hold the surface (from where the ray comes down to its maximum) or over a block the ray
  // passes above; each lane in a block's cells looks at its cell, whose crossing ends its
  // march, and moves on to the next cell or out of the block.
  auto step = [&](Packet<V>& q) {
    const I walking = q.active & ~q.in_cells;
    if (V::any(walking)) {
      const D t_exit = vmin(q.tbx, q.tby);
      const D t_lv = vmin(t_exit, q.te);
      const J bidx = __builtin_convertvector(walking ? q.by * nb_d + q.bx : zero, J);
      F bmax_f;
      for (int k = 0; k < L; ++k) bmax_f[k] = q.bm[bidx[k]];
      const D bmax = __builtin_convertvector(bmax_f, D);
      const I enter = walking & (oz + t_lv * q.dz <= bmax);
      if (V::any(enter)) {
        const D ta_e = vmax(q.t, (bmax - oz) * q.inv_dz);
        const D bi = q.bx * block, bj = q.by * block;
        // (Truncation is the floor here, as in the march: only a rounding error can make the
        // coordinate negative.)
        D ci_e = __builtin_convertvector(__builtin_convertvector(q.px0 + ta_e * q.du, J), D);
        D cj_e = __builtin_convertvector(__builtin_convertvector(q.py0 + ta_e * q.dw, J), D);
        ci_e = ci_e < bi ? bi : (bi + last_cell < ci_e ? bi + last_cell : ci_e);
        cj_e = cj_e < bj ? bj : (bj + last_cell < cj_e ? bj + last_cell : cj_e);
        q.ci = enter ? ci_e : q.ci;
        q.cj = enter ? cj_e : q.cj;
        q.ta = enter ? ta_e : q.ta;
        q.t_leave = enter ? t_lv : q.t_leave;
        q.tx = enter ? (q.ci + q.up_xd - q.px0) * q.inv_du + q.inf_x : q.tx;
        q.ty = enter ? (q.cj + q.up_yd - q.py0) * q.inv_dw + q.inf_y : q.ty;
        q.in_cells |= enter;
      }
      const I over = walking & ~enter;
      if (V::any(over)) nextBlock(q, over, t_exit);
    }
    const I cells = q.active & q.in_cells;
    if (!V::any(cells)) return;
    const D tb = vmin(vmin(q.tx, q.ty), q.t_leave);
    const J idx = __builtin_convertvector(cells ? q.ci * stride_d + q.cj : zero, J);
    F v00, v10, v01, v11;
    const float* corner[L];
    std::size_t strides[L];
    for (int k = 0; k < L; ++k) {
      corner[k] = q.h + idx[k];
      strides[k] = static_cast<std::size_t>(stride);
    }
    cellCorners(corner, strides, &v00, &v10, &v01, &v11);
    const I below = cells & (V::splat(oz) + tb * q.dz <= cellMax(v00, v10, v01, v11));
    I hit = below & ~below;
    if (V::any(below)) {
      const D ua = q.px0 + q.ta * q.du - q.ci;
      const D wa = q.py0 + q.ta * q.dw - q.cj;
      const CellCrossingOf<D> x = cellCrossing(v00, v10, v01, v11, ua, wa, oz + q.ta * q.dz, q.dz, q.du, q.dw);
      // The roots only where a lane may cross: already below (f0 <= 0), or below again within
      // the cell (the bracket), so a step none of whose lanes crosses its cell skips the
      // square root and divisions.
      const RootBracketOf<D> bracket = bracketBilinearRootsUnlessDips(x.f0, x.f1, x.f2, vmax(tb - q.ta, zero), below);
      const I may = below & ((x.f0 <= zero) | ~bracket.none);
      if (V::any(may)) {
        // Each of these lanes crosses its cell, so its march ends here whatever its root:
        // firstBilinearRoot's tau is 0 where f0 <= 0, and otherwise, with a bracket, a root
        // clamped into [0, hi] or the chord's f0 hi / (f0 - f_hi), f0 > 0 >= f_hi, never -1.
        // So the next step waits on the bracket only, not on the square root and divisions.
        hit = may;
        q.active &= ~hit;
        const D root = firstBilinearRoots(x.f0, x.f1, x.f2, bracket);
        const D tau = x.f0 <= zero ? zero : root;
        storeHits(hits + q.base, hit, q.ta + tau, (x.e10 + x.kk * (wa + tau * q.dw)) * q.inv,
                  (x.e01 + x.kk * (ua + tau * q.du)) * q.inv);
      }
    }
    const I stepping = cells & ~hit & (tb < q.t_leave);
    const I along_x = q.tx <= q.ty;
    const I move_x = stepping & along_x, move_y = stepping & ~along_x;
    q.ta = stepping ? tb : q.ta;
    q.ci = move_x ? q.ci + q.si : q.ci;
    q.cj = move_y ? q.cj + q.sj : q.cj;
    q.tx = move_x ? q.tx + q.step_x : q.tx;
    q.ty = move_y ? q.ty + q.step_y : q.ty;
    const D in_i = q.ci - q.bx * block, in_j = q.cj - q.by * block;
    const I inside = (in_i >= zero) & (in_i <= last_cell) & (in_j >= zero) & (in_j <= last_cell);
    // Out of the block (t_leave is its exit unless the range ends inside it).
    const I out_of_block = cells & ~hit & ~(stepping & inside);
    if (V::any(out_of_block)) {
      q.in_cells &= ~out_of_block;
      nextBlock(q, out_of_block, q.t_leave);
    }
  };
  for (int base = 0; base < full; base += L) {
    D dx, dy, dz, t0v, t1v, pa;
    loadDirs(dirs + base, &dx, &dy, &dz);
    std::memcpy(&t0v, t0s + base, sizeof t0v);
    std::memcpy(&t1v, t1s + base, sizeof t1v);
    std::memcpy(&pa, pixel_angles + base, sizeof pa);
    clearHits<L>(hits + base);
    // A ray that does not descend, or whose range misses the relief, meets nothing.
    const I descends = dz < zero;
    const D inv_dz = V::splat(1.0) / dz;
    const D ts = vmax(t0v, (V::splat(max_h) - oz) * inv_dz);
    const D te = vmin(t1v, (V::splat(min_h) - oz) * inv_dz);
    I live = descends & (ts < te);
    if (!V::any(live)) continue;
    // One level and one tile for the packet where its rays start (the first live lane's); a
    // ray that starts elsewhere goes on by itself. The level: levelFor(ts * pa) lane by lane
    // (at the march's t_level with one level per ray).
    const D t_level = one_level ? (V::splat(level_h) - oz) * inv_dz : ts;
    const D lf = levelsFor(t_level * pa * inv_texel_[0], max_level_);
    const int first = __builtin_ctz(static_cast<unsigned>(V::movemask(live)));
    const D lv = V::floor(lf);
    const int level = static_cast<int>(lv[first]);
    const double inv = inv_texel_[static_cast<std::size_t>(level)];
    const double texel = texel_[static_cast<std::size_t>(level)];
    const double gx0 = o.x() * inv - 0.5, gy0 = o.y() * inv - 0.5;
    const D du = dx * inv, dw = dy * inv;
    // The texel (floorTexel) and tile of each lane's start.
    D gi = floorTexelv(gx0 + ts * du), gj = floorTexelv(gy0 + ts * dw);
    const double inv_n = 1.0 / n;
    const D tix = V::floor(gi * inv_n), tiy = V::floor(gj * inv_n);
    const I apart = live & ((lv != V::splat(lv[first])) | (tix != V::splat(tix[first])) | (tiy != V::splat(tiy[first])));
    if (V::any(apart)) {
      for (int k = 0; k < L; ++k)
        if (apart[k]) handOff(base + k, t0v[k]);
      live &= ~apart;
    }
    const auto ix = static_cast<std::int64_t>(tix[first]), iy = static_cast<std::int64_t>(tiy[first]);
    const Tile& tile = fetch(level, ix, iy);
    const double ti0 = tix[first] * n, tj0 = tiy[first] * n;
    const double px0 = gx0 - ti0, py0 = gy0 - tj0;
    const I up_x = dx > zero, up_y = dy > zero;  // -1 where the ray goes towards +x (+y), else 0
    const D inv_dx = vabs(dx) > V::splat(1e-300) ? V::splat(1.0) / dx : zero;
    const D inv_dy = vabs(dy) > V::splat(1e-300) ? V::splat(1.0) / dy : zero;
    const D inv_du = inv_dx * texel, inv_dw = inv_dy * texel;
    const D step_x = inv_du != zero ? vabs(inv_du) : inf;
    const D step_y = inv_dw != zero ? vabs(inv_dw) : inf;
    const D inf_x = inv_dx != zero ? zero : inf, inf_y = inv_dy != zero ? zero : inf;
    const D nudge = V::splat(1e-4) * vmin(step_x, step_y);
    // From here on the footprint may ask for a coarser level (as the march's t_level_up).
    const D t_level_up =
        !one_level && level + 1 < levels ? (pa > zero ? V::splat(texel_[static_cast<std::size_t>(level + 1)]) / pa : inf) : inf;
    // Down to the tile's maximum, where the ray passes above it (as the march's locate; one
    // that leaves the tile first goes on in the march from the next tile).
    const double tile_max = static_cast<double>(tile.max_height);
    const I above = live & (oz + ts * dz > V::splat(tile_max));
    D t = ts;
    if (V::any(above)) {
      // Where each ray leaves the tile (the march's leaveAt, lane by lane).
      const D leave_x = inv_du > zero ? (V::splat(ti0 + n) - gx0) * inv_du : (inv_du < zero ? (V::splat(ti0) - gx0) * inv_du : inf);
      const D leave_y = inv_dw > zero ? (V::splat(tj0 + n) - gy0) * inv_dw : (inv_dw < zero ? (V::splat(tj0) - gy0) * inv_dw : inf);
      const D t_tile = vmin(leave_x, leave_y);
      const D t_below = (V::splat(tile_max) - oz) * inv_dz;
      const I passes = above & (t_below >= t_tile);
      if (V::any(passes)) {
        for (int k = 0; k < L; ++k)
          if (passes[k]) handOff(base + k, t_tile[k] + nudge[k]);
        live &= ~passes;
      }
      const I down = above & ~passes;
      t = down ? t_below : t;
      const D lo_i = V::splat(ti0), hi_i = V::splat(ti0 + n - 1), lo_j = V::splat(tj0), hi_j = V::splat(tj0 + n - 1);
      const D gi_d = floorTexelv(gx0 + t * du), gj_d = floorTexelv(gy0 + t * dw);
      gi = down ? (gi_d < lo_i ? lo_i : (hi_i < gi_d ? hi_i : gi_d)) : gi;
      gj = down ? (gj_d < lo_j ? lo_j : (hi_j < gj_d ? hi_j : gj_d)) : gj;
    }
    // Each lane as the march's state: where it is (t), its block (bx, by) in the tile and where
    // it crosses the next block boundary along x and y (tbx, tby), as doubles (exact integers
    // for the indices: all their arithmetic and tests are native vector operations); once in a
    // block's cells, its cell (ci, cj), where it entered it (ta), where it crosses the next
    // cell boundaries (tx, ty) and where it leaves the block or its range (t_leave).
    const D bx = V::floor((gi - ti0) * (1.0 / kBlock)), by = V::floor((gj - tj0) * (1.0 / kBlock));
    if (!V::any(live)) continue;
    const D one = V::splat(1.0);
    Packet<V> q;
    q.base = base;
    q.h = tile.height.data();
    q.bm = tile.block_max.data();
    q.px0 = px0;
    q.py0 = py0;
    q.inv = inv;
    q.dz = dz;
    q.du = du;
    q.dw = dw;
    q.inv_dz = inv_dz;
    q.te = te;
    q.inv_du = inv_du;
    q.inv_dw = inv_dw;
    q.step_x = step_x;
    q.step_y = step_y;
    q.inf_x = inf_x;
    q.inf_y = inf_y;
    q.nudge = nudge;
    q.t_level_up = t_level_up;
    q.si = up_x ? one : -one;
    q.sj = up_y ? one : -one;
    q.up_xd = up_x ? one : zero;
    q.up_yd = up_y ? one : zero;
    q.dtbx = block * step_x;
    q.dtby = block * step_y;
    q.t = t;
    q.bx = bx;
    q.by = by;
    q.tbx = ((bx + q.up_xd) * block - px0) * inv_du + inf_x;
    q.tby = ((by + q.up_yd) * block - py0) * inv_dw + inf_y;
    q.ci = q.cj = q.ta = q.tx = q.ty = q.t_leave = zero;
    q.active = live;
    q.in_cells = live & ~live;
    while (V::any(q.active)) step(q);
  }

  packet_rays_ += static_cast<std::uint64_t>(full - n_left);
  for (int k = full; k < count; ++k) {
    hits[k] = SurfaceHit();
    handOff(k, t0s[k]);
  }
  return n_left;
}

}  // namespace agrivo::sim
