// A design study for issue 3's height-field speed (a program, not a test or a project command):
// can the visible cell of each sub-sample be found by rasterizing the height field's cells,
// instead of by the ray march (Terrain::Sampler::firstHits)?
//
// One downward frame of the seed-001 rig (640x480, f = 574 px, 0.453 m above the ground,
// 2x2 super-sampling) over a named material, standing at the origin:
//   march:  firstHits for every sub-sample ray, in packets of 64 as the renderer casts them;
//   raster: the grid vertices of the level most samples are marched at, projected with the
//           camera model; each bilinear cell drawn as two triangles into a sub-sample buffer
//           with a depth test (1 / depth, affine in the image); then, per sub-sample, the
//           exact crossing of its ray with the bilinear surface of the cell found (the same
//           quadratic as the march's).
// Both are timed in the same run (best of --reps), and their hits compared sample by sample.
// The study covers one level and a pinhole or distorted camera; the tilted rig, whose levels
// change across the image, and the fallback to the march for samples without a cell are left
// to the renderer's implementation.
//
// Usage: study_raster_visibility [MATERIAL] [REPS]     (defaults: soil 5)

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/renderer.h"

namespace {

using namespace agrivo;
using namespace agrivo::sim;
using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point a) { return std::chrono::duration<double, std::milli>(Clock::now() - a).count(); }

// The first root in [0, len] of f0 + f1 tau + f2 tau^2 with f0 > 0, or -1 (as in terrain.cpp).
double firstRoot(double f0, double f1, double f2, double len) {
  auto f = [&](double tau) { return f0 + tau * (f1 + tau * f2); };
  double hi = len;
  double f_hi = f(len);
  if (!(f_hi <= 0.0)) {
    if (!(f2 > 0.0)) return -1.0;
    const double tv = -f1 / (2.0 * f2);
    if (!(tv > 0.0 && tv < len)) return -1.0;
    const double f_v = f(tv);
    if (!(f_v <= 0.0)) return -1.0;
    hi = tv;
    f_hi = f_v;
  }
  double tau = -1.0;
  if (std::fabs(f2) * hi * hi > 1e-9 * (std::fabs(f0) + std::fabs(f_hi))) {
    const double disc = std::max(0.0, f1 * f1 - 4.0 * f2 * f0);
    const double q = -0.5 * (f1 + std::copysign(std::sqrt(disc), f1));
    const double r1 = q / f2, r2 = q != 0.0 ? f0 / q : r1;
    const double slack = 1e-9 * hi + 1e-15;
    double best = std::numeric_limits<double>::infinity();
    if (r1 >= -slack && r1 <= hi + slack) best = r1;
    if (r2 >= -slack && r2 <= hi + slack) best = std::min(best, r2);
    if (best < std::numeric_limits<double>::infinity()) tau = std::clamp(best, 0.0, hi);
  }
  return tau >= 0.0 ? tau : f0 * hi / (f0 - f_hi);
}

}  // namespace

int main(int argc, char** argv) try {
  const std::string material = argc > 1 ? argv[1] : "soil";
  const int reps = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  auto scene = std::make_shared<Scene>();
  scene->ground = std::make_shared<Terrain>(makeMaterial(material, 1));
  const Terrain& ground = *scene->ground;
  if (ground.isFlat()) throw InvalidArgument("material '" + material + "' is flat: no height field to study");
  Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 574.0;
  cam.cx = 319.5;
  cam.cy = 239.5;
  const SE3d T_BS = cameraMountPose(0.0, 0.0, 0.453, kPi / 2);
  RenderOptions ropt;
  ropt.threads = 1;
  Renderer renderer(scene, cam, T_BS, ropt);
  renderer.renderRadiance(SE3d(), 0);  // generates and caches the tiles both methods read
  const SE3d T_ws = T_BS;
  const Eigen::Matrix3d R = T_ws.rotation();
  const Eigen::Vector3d o = T_ws.translation();

  // Sub-sample rays as the renderer makes them (directions rounded to float, then rotated).
  constexpr int ss = 2;
  const int W2 = cam.width * ss, H2 = cam.height * ss;
  const std::size_t N = static_cast<std::size_t>(W2) * H2;
  std::vector<Eigen::Vector3d> d(N, Eigen::Vector3d(0.0, 0.0, 1.0));
  std::vector<double> fa(N, 0.0), t0(N, 0.0), t1(N, std::numeric_limits<double>::infinity());
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      Eigen::Vector3d r0, r1;
      double ang = 1.0 / cam.fx;
      if (cam.unproject({u - 0.5, v + 0.0}, &r0) && cam.unproject({u + 0.5, v + 0.0}, &r1))
        ang = std::acos(std::clamp(r0.dot(r1), -1.0, 1.0));
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          const std::size_t k = static_cast<std::size_t>(v * ss + sy) * W2 + static_cast<std::size_t>(u * ss + sx);
          Eigen::Vector3d ray;
          if (!cam.unproject({u - 0.5 + (sx + 0.5) / ss, v - 0.5 + (sy + 0.5) / ss}, &ray)) continue;
          d[k] = R * ray.cast<float>().cast<double>();
          fa[k] = ang / ss / std::sqrt(std::max(-d[k].z(), 1e-3));
        }
    }

  // The march.
  Terrain::Sampler sampler(ground);
  std::vector<Terrain::Sampler::SurfaceHit> ref(N);
  double march_ms = std::numeric_limits<double>::infinity();
  for (int rep = 0; rep < reps; ++rep) {
    const auto a = Clock::now();
    for (std::size_t b = 0; b < N; b += 64) {
      const int m = static_cast<int>(std::min<std::size_t>(64, N - b));
      sampler.firstHits(o, &d[b], m, &t0[b], &t1[b], &fa[b], &ref[b]);
    }
    march_ms = std::min(march_ms, msSince(a));
  }
  std::map<int, long> levels;
  for (std::size_t k = 0; k < N; ++k)
    if (ref[k].t > 0.0) ++levels[static_cast<int>(sampler.levelFor(ref[k].t * fa[k]))];
  int L = 0;
  long most = 0;
  for (const auto& [l, c] : levels)
    if (c > most) {
      most = c;
      L = l;
    }

  // The raster.
  const int n = ground.options().tile_texels;
  const int stride = n + 1;
  int shift = 0;
  while ((1 << shift) < n) ++shift;
  const double texel = ground.finestTexel() * std::ldexp(1.0, L), inv = 1.0 / texel;
  const double max_h = ground.maxHeight(), min_h = ground.minHeight();
  const Eigen::Matrix3d Rt = R.transpose();
  std::vector<float> depth(N), pu, pv, pw, ph;
  std::vector<std::int64_t> cell_of(N);
  std::vector<double> t_r(N);
  std::vector<char> flagged(N, 0);
  const int kBack = argc > 3 ? std::atoi(argv[3]) : 2;
  std::map<std::pair<std::int64_t, std::int64_t>, std::shared_ptr<const Terrain::Tile>> tiles;
  double raster_ms = std::numeric_limits<double>::infinity();
  long vertices = 0, cells = 0, no_cell = 0;
  std::int64_t grid_nj = 1;
  for (int rep = 0; rep < reps; ++rep) {
    const auto a = Clock::now();
    // The grid over what the corner rays see between the highest and lowest ground.
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
    for (const std::size_t k : {std::size_t{0}, static_cast<std::size_t>(W2 - 1), N - static_cast<std::size_t>(W2), N - 1})
      for (const double z : {max_h, min_h}) {
        const double t = (z - o.z()) / d[k].z();
        xmin = std::min(xmin, o.x() + t * d[k].x());
        xmax = std::max(xmax, o.x() + t * d[k].x());
        ymin = std::min(ymin, o.y() + t * d[k].y());
        ymax = std::max(ymax, o.y() + t * d[k].y());
      }
    const auto i0 = static_cast<std::int64_t>(std::floor(xmin * inv - 0.5)) - 1;
    const auto i1 = static_cast<std::int64_t>(std::floor(xmax * inv - 0.5)) + 2;
    const auto j0 = static_cast<std::int64_t>(std::floor(ymin * inv - 0.5)) - 1;
    const auto j1 = static_cast<std::int64_t>(std::floor(ymax * inv - 0.5)) + 2;
    const int ni = static_cast<int>(i1 - i0 + 1), nj = static_cast<int>(j1 - j0 + 1);
    grid_nj = nj;
    const std::size_t nv = static_cast<std::size_t>(ni) * nj;
    pu.assign(nv, std::numeric_limits<float>::quiet_NaN());
    pv.assign(nv, 0.f);
    pw.assign(nv, 0.f);
    ph.assign(nv, 0.f);
    vertices = static_cast<long>(nv);
    for (int ai = 0; ai < ni; ++ai)
      for (int aj = 0; aj < nj; ++aj) {
        const std::int64_t gi = i0 + ai, gj = j0 + aj;
        auto& tile = tiles[{gi >> shift, gj >> shift}];
        if (!tile) tile = ground.tile(L, gi >> shift, gj >> shift);
        const float h = tile->height[static_cast<std::size_t>(gi & (n - 1)) * stride + static_cast<std::size_t>(gj & (n - 1))];
        const Eigen::Vector3d pc = Rt * (Eigen::Vector3d((static_cast<double>(gi) + 0.5) * texel,
                                                         (static_cast<double>(gj) + 0.5) * texel,
                                                         static_cast<double>(h)) - o);
        Eigen::Vector2d uv;
        const std::size_t q = static_cast<std::size_t>(ai) * nj + aj;
        ph[q] = h;
        if (!cam.project(pc, &uv)) continue;
        // Sub-sample buffer coordinates: sub-sample (bu, bv) lies at ((bu + 0.5) / ss - 0.5, ...).
        pu[q] = static_cast<float>((uv.x() + 0.5) * ss - 0.5);
        pv[q] = static_cast<float>((uv.y() + 0.5) * ss - 0.5);
        pw[q] = static_cast<float>(1.0 / pc.z());
      }
    std::fill(depth.begin(), depth.end(), 0.f);
    std::fill(cell_of.begin(), cell_of.end(), -1);
    auto triangle = [&](std::size_t qa, std::size_t qb, std::size_t qc, std::int64_t id) {
      const float ax = pu[qa], ay = pv[qa], bx = pu[qb], by = pv[qb], cx = pu[qc], cy = pv[qc];
      const float area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
      if (!(std::fabs(area) > 1e-12f)) return;  // also a vertex that did not project (NaN)
      const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({ax, bx, cx}))));
      const int x1 = std::min(W2 - 1, static_cast<int>(std::floor(std::max({ax, bx, cx}))));
      const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({ay, by, cy}))));
      const int y1 = std::min(H2 - 1, static_cast<int>(std::floor(std::max({ay, by, cy}))));
      const float ia = 1.f / area;
      for (int y = y0; y <= y1; ++y) {
        const auto fy = static_cast<float>(y);
        for (int x = x0; x <= x1; ++x) {
          const auto fx = static_cast<float>(x);
          const float e0 = ((bx - fx) * (cy - fy) - (by - fy) * (cx - fx)) * ia;
          const float e1 = ((cx - fx) * (ay - fy) - (cy - fy) * (ax - fx)) * ia;
          const float e2 = 1.f - e0 - e1;
          if (e0 < -1e-4f || e1 < -1e-4f || e2 < -1e-4f) continue;
          const float w = e0 * pw[qa] + e1 * pw[qb] + e2 * pw[qc];
          const std::size_t k = static_cast<std::size_t>(y) * W2 + static_cast<std::size_t>(x);
          if (w > depth[k]) {
            depth[k] = w;
            cell_of[k] = id;
          }
        }
      }
    };
    cells = 0;
    for (int ai = 0; ai + 1 < ni; ++ai)
      for (int aj = 0; aj + 1 < nj; ++aj) {
        const std::size_t q00 = static_cast<std::size_t>(ai) * nj + aj, q10 = q00 + nj;
        const std::int64_t id = static_cast<std::int64_t>(q00);
        ++cells;
        triangle(q00, q10, q10 + 1, id);
        triangle(q00, q10 + 1, q00 + 1, id);
      }
    // The exact crossing inside the cell found.
    no_cell = 0;
    std::fill(flagged.begin(), flagged.end(), 0);
    for (std::size_t k = 0; k < N; ++k) {
      t_r[k] = -1.0;
      if (cell_of[k] < 0 || !(d[k].z() < 0.0)) {
        ++no_cell;
        continue;
      }
      const auto q = static_cast<std::size_t>(cell_of[k]);
      const std::int64_t gi = i0 + static_cast<std::int64_t>(q / static_cast<std::size_t>(nj));
      const std::int64_t gj = j0 + static_cast<std::int64_t>(q % static_cast<std::size_t>(nj));
      const auto v00 = static_cast<double>(ph[q]), v10 = static_cast<double>(ph[q + static_cast<std::size_t>(nj)]);
      const auto v01 = static_cast<double>(ph[q + 1]), v11 = static_cast<double>(ph[q + static_cast<std::size_t>(nj) + 1]);
      const double gx0 = o.x() * inv - 0.5 - static_cast<double>(gi), gy0 = o.y() * inv - 0.5 - static_cast<double>(gj);
      const double du = d[k].x() * inv, dw = d[k].y() * inv;
      double ta = (max_h - o.z()) / d[k].z(), tb = (min_h - o.z()) / d[k].z();
      auto slab = [&](double g0, double dg) {
        if (dg == 0.0) return;
        double p = -g0 / dg, r = (1.0 - g0) / dg;
        if (p > r) std::swap(p, r);
        ta = std::max(ta, p);
        tb = std::min(tb, r);
      };
      slab(gx0, du);
      slab(gy0, dw);
      if (!(ta < tb)) {
        ++no_cell;
        continue;
      }
      const double ua = gx0 + ta * du, wa = gy0 + ta * dw;
      const double e10 = v10 - v00, e01 = v01 - v00, kk = v00 - v10 - v01 + v11;
      const double f0 = o.z() + ta * d[k].z() - (v00 + e10 * ua + e01 * wa + kk * ua * wa);
      const double f1 = d[k].z() - (e10 + kk * wa) * du - (e01 + kk * ua) * dw, f2 = -kk * du * dw;
      const double tau = f0 <= 0.0 ? 0.0 : firstRoot(f0, f1, f2, tb - ta);
      if (tau < 0.0) {
        ++no_cell;
        continue;
      }
      t_r[k] = ta + tau;
      // The cells the ray crossed just before this one (up to kBack): a crossing there means a
      // cell in front that the triangles missed, or that the ray entered below the surface.
      if (f0 <= 0.0 && ta > (max_h - o.z()) / d[k].z()) flagged[k] = 1;
      double t_in = ta;
      for (int back = 0; back < kBack && !flagged[k]; ++back) {
        const double tp = t_in - 1e-9;
        const double gxp = o.x() * inv - 0.5 + tp * du, gyp = o.y() * inv - 0.5 + tp * dw;
        const double ci = std::floor(gxp), cj = std::floor(gyp);
        const double lx = o.x() * inv - 0.5 - ci, ly = o.y() * inv - 0.5 - cj;
        double pa = (max_h - o.z()) / d[k].z(), pb = t_in;
        auto slab2 = [&](double g0, double dg) {
          if (dg == 0.0) return;
          double p = -g0 / dg, r = (1.0 - g0) / dg;
          if (p > r) std::swap(p, r);
          pa = std::max(pa, p);
          pb = std::min(pb, r);
        };
        slab2(lx, du);
        slab2(ly, dw);
        if (!(pa < pb)) break;
        const auto gi2 = static_cast<std::int64_t>(ci), gj2 = static_cast<std::int64_t>(cj);
        const std::int64_t ai2 = gi2 - i0, aj2 = gj2 - j0;
        if (ai2 < 0 || aj2 < 0 || ai2 + 1 >= ni || aj2 + 1 >= nj) break;
        const std::size_t q2 = static_cast<std::size_t>(ai2) * nj + static_cast<std::size_t>(aj2);
        const auto w00 = static_cast<double>(ph[q2]), w10 = static_cast<double>(ph[q2 + static_cast<std::size_t>(nj)]);
        const auto w01 = static_cast<double>(ph[q2 + 1]), w11 = static_cast<double>(ph[q2 + static_cast<std::size_t>(nj) + 1]);
        const double ub = lx + pa * du, wb = ly + pa * dw;
        const double g10 = w10 - w00, g01 = w01 - w00, gk = w00 - w10 - w01 + w11;
        const double h0 = o.z() + pa * d[k].z() - (w00 + g10 * ub + g01 * wb + gk * ub * wb);
        const double h1 = d[k].z() - (g10 + gk * wb) * du - (g01 + gk * ub) * dw, h2 = -gk * du * dw;
        if (h0 <= 0.0 || firstRoot(h0, h1, h2, pb - pa) >= 0.0) flagged[k] = 1;
        t_in = pa;
      }
    }
    raster_ms = std::min(raster_ms, msSince(a));
  }

  // Samples at an occlusion edge: a neighbour's cell (left, right, above, below) is not the
  // sample's or one next to it. These would be marched.
  std::vector<char> edge(N, 0);
  long edges = 0;
  for (int y = 0; y < H2; ++y)
    for (int x = 0; x < W2; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * W2 + static_cast<std::size_t>(x);
      if (cell_of[k] < 0) continue;
      const std::int64_t ci = cell_of[k] / grid_nj, cj = cell_of[k] % grid_nj;
      auto apart = [&](std::size_t k2) {
        if (cell_of[k2] < 0) return true;
        return std::abs(cell_of[k2] / grid_nj - ci) > 1 || std::abs(cell_of[k2] % grid_nj - cj) > 1;
      };
      if ((x > 0 && apart(k - 1)) || (x + 1 < W2 && apart(k + 1)) || (y > 0 && apart(k - static_cast<std::size_t>(W2))) ||
          (y + 1 < H2 && apart(k + static_cast<std::size_t>(W2)))) {
        edge[k] = 1;
        ++edges;
      }
    }
  long other_level = 0, same = 0, differ = 0, differ_big = 0, differ_unflagged = 0;
  double max_diff = 0.0;
  for (std::size_t k = 0; k < N; ++k) {
    if (!(ref[k].t > 0.0) || t_r[k] < 0.0) continue;
    if (static_cast<int>(sampler.levelFor(ref[k].t * fa[k])) != L) {
      ++other_level;
      continue;
    }
    const double diff = std::fabs(t_r[k] - ref[k].t);
    if (diff < 1e-9) {
      ++same;
    } else {
      ++differ;
      if (!flagged[k]) {
        ++differ_unflagged;
        std::printf("unflagged: sample %zu t %.9f vs march %.9f (diff %.3g)\n", k, t_r[k], ref[k].t, diff);
      }
      max_diff = std::max(max_diff, diff);
      if (diff > 1e-4) ++differ_big;
    }
  }
  std::printf("material %s, level %d (texel %.3f mm), heights %.1f .. %.1f mm, %zu sub-samples\n", material.c_str(), L,
              texel * 1e3, min_h * 1e3, max_h * 1e3, N);
  std::printf("march:  %.1f ms (best of %d)\n", march_ms, reps);
  std::printf("raster: %.1f ms (best of %d; %ld vertices, %ld cells): %.2f of the march's time\n", raster_ms, reps,
              vertices, cells, raster_ms / march_ms);
  std::printf("hits: %ld the same as the march's (|dt| < 1e-9 m), %ld differ (%ld by more than 0.1 mm, at most %.3g m),\n"
              "      %ld without a cell or a crossing in it (the march's to do), %ld marched at another level\n",
              same, differ, differ_big, max_diff, no_cell, other_level);
  long nflag = 0;
  for (const char f : flagged) nflag += f;
  std::printf("flagged by the %d cells before: %ld samples; %ld of the differing are not among them (edges %ld)\n", kBack,
              nflag, differ_unflagged, edges);
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "study_raster_visibility: %s\n", e.what());
  return 1;
}
