#pragma once
// GroundRaster::hits() in vector lanes, written once for any lane count L:
// GroundRaster::hitLanes<L>. ground_raster_packets.cpp instantiates it with 4 lanes (AVX2),
// ground_raster_cells16.cpp with 8 (AVX-512): each lane does hitOne's operations (the check of
// the footprint's level, the 2D DDA from the cell found, each cell's maximum and quadratic,
// the checks that leave a ray to the march) on the same values and in the same order, so the
// hits are hitOne's to the bit at either width. The lanes look at the cell each ray's
// sub-sample found (GroundRaster::kLaneSteps cells); a ray that does not cross it there is
// finished one by one (hit()), so that the group does not walk on for its sake.
//
// Include it only from those two files, inside their `#pragma GCC target` regions, after
// packet_math.h (and packet_math8.h for 8 lanes).

namespace agrivo::sim {

template <int L>
int GroundRaster::hitLanes(const std::size_t* samples, const Eigen::Vector3d* dirs, const double* footprint_angles,
                           const double* t_ends, int count, Terrain::Sampler::SurfaceHit* out, int* left) const {
  using V = Lanes<L>;
  using D = typename V::D;
  using I = typename V::I;
  using F = typename V::F;
  using J = typename V::J;
  constexpr int kChunk = 64;
  const D zero = V::splat(0.0), one = V::splat(1.0), inf = V::splat(kInf), minus_inf = V::splat(-kInf);
  const double oz = o_.z();
  const float* heights = heights_.data();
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
    for (int c = 0; c < n_cand; c += L) {
      const int lanes = n_cand - c < L ? n_cand - c : L;
      // Each lane's ray, cell and grid (a missing lane repeats the group's first ray). Mostly
      // four consecutive rays of consecutive sub-samples in one grid: loaded as vectors.
      D dx, dy, dz, fa, t_end, ai, aj, inv_texel, gx, gy, gbase, gni, gnj, r_lo, r_hi;
      I live = V::splatI(-1);
      const int k0 = base + cand[c];
      const std::size_t s0 = samples[k0];
      bool run = lanes == L && cand[c + L - 1] == cand[c] + L - 1;
      for (int l = 1; run && l < L; ++l) run = samples[k0 + l] == s0 + static_cast<std::size_t>(l);
      // (A run whose cells all lie in one grid.)
      const std::uint8_t slot = !run ? 0 : level_[s0];
      for (int l = 1; run && l < L; ++l) run = level_[s0 + static_cast<std::size_t>(l)] == slot;
      if (run) {
        loadDirs(dirs + k0, &dx, &dy, &dz);
        std::memcpy(&fa, footprint_angles + k0, sizeof fa);
        std::memcpy(&t_end, t_ends + k0, sizeof t_end);
        J id;
        for (int l = 0; l < L; ++l) id[l] = nearest_[s0 + static_cast<std::size_t>(l)].id;
        ai = __builtin_convertvector(id >> 16, D);
        aj = __builtin_convertvector(id & 0xFFFF, D);
        const Grid& g = grids_[slot];
        inv_texel = V::splat(g.inv_texel);
        gx = V::splat(g.gx);
        gy = V::splat(g.gy);
        gbase = V::splat(static_cast<double>(g.base));
        gni = V::splat(g.ni);
        gnj = V::splat(g.nj);
        r_lo = V::splat(g.r_lo);
        r_hi = V::splat(g.r_hi);
      } else {
        for (int l = 0; l < L; ++l) {
          const int k = base + cand[c + (l < lanes ? l : 0)];
          const std::size_t smp = samples[k];
          const std::int32_t id = nearest_[smp].id;
          const Grid& g = grids_[level_[smp]];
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
      const D inv_dz = one / dz;
      const D t_top_raw = (V::splat(max_h_) - oz) * inv_dz;
      const D t_top = zero < t_top_raw ? t_top_raw : zero;
      const D t_bot = (V::splat(min_h_) - oz) * inv_dz;
      const D r_level = (V::splat(level_h_) - oz) * inv_dz * fa * inv_texel0_;
      live &= (r_level >= r_lo) & (r_level < r_hi);
      const D du = dx * inv_texel, dw = dy * inv_texel;
      // (Entering the relief within the grid.)
      const D enter_u = gx + t_top * du, enter_w = gy + t_top * dw;
      live &= (enter_u >= zero) & (enter_w >= zero) & (enter_u <= gni - one) & (enter_w <= gnj - one);
      const I pos_x = du > zero, pos_y = dw > zero;
      const D sx = pos_x ? one : -one, sy = pos_y ? one : -one;
      const I has_x = du != zero, has_y = dw != zero;
      const D inv_x = one / du, inv_y = one / dw;  // (+-inf where du or dw is 0: not used there)
      const D step_x = has_x ? vabs(inv_x) : inf, step_y = has_y ? vabs(inv_y) : inf;
      const D enter_x = has_x ? ((ai + (pos_x ? zero : one)) - gx) * inv_x : minus_inf;
      const D enter_y = has_y ? ((aj + (pos_y ? zero : one)) - gy) * inv_y : minus_inf;
      D fx_exit = has_x ? enter_x + step_x : inf, fy_exit = has_y ? enter_y + step_y : inf;
      const D enter = enter_x < enter_y ? enter_y : enter_x;
      const D ta = t_top < enter ? enter : t_top;
      const D exit = fy_exit < fx_exit ? fy_exit : fx_exit;
      const D tb = exit < t_bot ? exit : t_bot;
      live &= ta < tb;
      // The walk: each live lane looks at its cell, and goes on to the next one until it finds
      // its crossing or is left to the march.
      D fi = ai, fj = aj, t_in = ta, t_out = tb;
      D tau = V::splat(-1.0), e10 = zero, e01 = zero, kk = zero, ua = zero, wa = zero;
      I found = live & ~live;
      // The rays still walking after kLaneSteps cells, to finish one by one.
      I again = live & ~live;
      for (int step = 0; step < kLaneSteps && V::any(live); ++step) {
        // The cell's corners (a lane not walking reads its ray's first cell, in its grid).
        const D at = gbase + (live ? fi : ai) * gnj + (live ? fj : aj);
        F v00, v10, v01, v11;
        const float* corner[L];
        std::size_t strides[L];
        for (int l = 0; l < L; ++l) {
          corner[l] = heights + static_cast<std::size_t>(at[l]);
          strides[l] = static_cast<std::size_t>(gnj[l]);
        }
        cellCorners(corner, strides, &v00, &v10, &v01, &v11);
        const I above = V::splat(oz) + t_out * dz > cellMax(v00, v10, v01, v11);
        const D c_ua = gx + t_in * du - fi;
        const D c_wa = gy + t_in * dw - fj;
        const CellCrossingOf<D> x =
            cellCrossing(v00, v10, v01, v11, c_ua, c_wa, oz + t_in * dz, dz, du, dw);
        // (The bracket's division only where a lane that may cross could dip, as the march's.)
        const D root = firstBilinearRoots(
            x.f0, x.f1, x.f2, bracketBilinearRootsUnlessDips(x.f0, x.f1, x.f2, t_out - t_in, live & ~above));
        const D c_tau = above ? V::splat(-2.0) : (x.f0 <= zero ? zero : root);
        const I hit = live & (c_tau >= zero);
        tau = hit ? c_tau : tau;
        e10 = hit ? x.e10 : e10;
        e01 = hit ? x.e01 : e01;
        kk = hit ? x.kk : kk;
        ua = hit ? c_ua : ua;
        wa = hit ? c_wa : wa;
        found |= hit;
        live &= ~hit;
        // (After the last cell in the lanes, hit() walks on from the start: the same checks.)
        if (step + 1 == kLaneSteps) {
          again = live;
          break;
        }
        // No crossing in this cell: on to the next, unless the walk or the relief ends here.
        live &= (step + 1 < kForward ? -1 : 0) & (t_out < t_bot);
        const I along_x = fx_exit <= fy_exit;
        const I move_x = live & along_x, move_y = live & ~along_x;
        fi = move_x ? fi + sx : fi;
        fx_exit = move_x ? fx_exit + step_x : fx_exit;
        fj = move_y ? fj + sy : fj;
        fy_exit = move_y ? fy_exit + step_y : fy_exit;
        live &= (fi >= zero) & (fj >= zero) & (fi + one < gni) &
                (fj + one < gnj);  // off the grid: march it
        const D next_exit = fy_exit < fx_exit ? fy_exit : fx_exit;
        const D next_out = next_exit < t_bot ? next_exit : t_bot;
        t_in = live ? t_out : t_in;
        t_out = live ? next_out : t_out;
        live &= t_in < t_out;
      }
      // Entering a cell below its surface: the ray crossed it before (the raster's rounding).
      found &= ~((tau == zero) & (t_in > t_top));
      const D t = t_in + tau;
      const D dzdx = (e10 + kk * (wa + tau * dw)) * inv_texel;
      const D dzdy = (e01 + kk * (ua + tau * du)) * inv_texel;
      // The march, up to t_end, would find this crossing, or none beyond t_end.
      const I within = t < t_end;
      const D t_out_v = within ? t : V::splat(-1.0);
      const D dzdx_out = within ? dzdx : zero, dzdy_out = within ? dzdy : zero;
      if (run) {
        storeHits(out + k0, found, t_out_v, dzdx_out, dzdy_out);
        for (int l = 0; l < L; ++l) leave[cand[c + l]] = !found[l];
      } else {
        for (int l = 0; l < lanes; ++l) {
          const int i = cand[c + l];
          if (found[l])
            out[base + i] = Terrain::Sampler::SurfaceHit{t_out_v[l], dzdx_out[l], dzdy_out[l]};
          else
            leave[i] = true;
        }
      }
      if (V::any(again)) {
        for (int l = 0; l < lanes; ++l) {
          if (!again[l]) continue;
          const int k = base + cand[c + l];
          leave[cand[c + l]] = !hit(samples[k], dirs[k], footprint_angles[k], t_ends[k], &out[k]);
        }
      }
    }
    for (int i = 0; i < m; ++i)
      if (leave[i]) left[n_left++] = base + i;
  }
  return n_left;
}

}  // namespace agrivo::sim
