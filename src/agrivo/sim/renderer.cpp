#include "agrivo/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <atomic>
#include <thread>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"

namespace agrivo::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Slab test: entry distance of the ray into the box, or +inf.
double intersectBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
                    const Eigen::Vector3d& hi, int* axis) {
  double t0 = 0.0, t1 = kInf;
  int entry_axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(d[a]) < 1e-15) {
      if (o[a] < lo[a] || o[a] > hi[a]) return kInf;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) {
      t0 = ta;
      entry_axis = a;
    }
    t1 = std::min(t1, tb);
    if (t0 > t1) return kInf;
  }
  if (entry_axis < 0) return kInf;  // origin inside the box
  *axis = entry_axis;
  return t0;
}

}  // namespace

bool RenderOptions::Check(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (supersampling < 1 || supersampling > 8) return fail("supersampling must be in [1, 8]");
  if (threads < 1 || threads > 256) return fail("threads must be in [1, 256]");
  if (!(march_step_texels > 0.0) || !(march_step_pixels > 0.0)) return fail("march steps must be > 0");
  if (refine_iterations < 1 || refine_iterations > 64) return fail("refine_iterations must be in [1, 64]");
  return true;
}

Renderer::Renderer(std::shared_ptr<const Scene> scene, Camera camera, SE3d T_BS, RenderOptions options)
    : scene_(std::move(scene)), camera_(std::move(camera)), T_BS_(T_BS), options_(options) {
  AGRIVO_CHECK(scene_ && scene_->ground, "Renderer needs a scene with a ground terrain");
  std::string why;
  if (!camera_.isValid(&why)) throw InvalidArgument("Renderer: invalid camera: " + why);
  if (!options_.Check(&why)) throw InvalidArgument("RenderOptions: " + why);

  const int ss = options_.supersampling;
  const int W = camera_.width, H = camera_.height;
  rays_s_.resize(static_cast<std::size_t>(W) * H * ss * ss);
  pixel_angle_.resize(static_cast<std::size_t>(W) * H);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::size_t k = 0;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      for (int sy = 0; sy < ss; ++sy) {
        for (int sx = 0; sx < ss; ++sx, ++k) {
          const Eigen::Vector2d uv(u - 0.5 + (sx + 0.5) / ss, v - 0.5 + (sy + 0.5) / ss);
          Eigen::Vector3d ray;
          if (camera_.unproject(uv, &ray))
            rays_s_[k] = ray.cast<float>();
          else
            rays_s_[k] = Eigen::Vector3f(nan, nan, nan);
        }
      }
      // Angle of one sub-sample: from the rays of the pixel's neighbours in u.
      Eigen::Vector3d r0, r1;
      const bool ok = camera_.unproject({u - 0.5, v + 0.0}, &r0) && camera_.unproject({u + 0.5, v + 0.0}, &r1);
      const double ang = ok ? std::acos(std::clamp(r0.dot(r1), -1.0, 1.0)) : 1.0 / camera_.fx;
      pixel_angle_[static_cast<std::size_t>(v) * W + u] = static_cast<float>(ang / ss);
    }
  }
}

RayHit Renderer::castRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d, TimeNs t_ns,
                         double pixel_angle) const {
  Terrain::Sampler sampler(*scene_->ground);
  return castRay(o, d, t_ns, pixel_angle, sampler);
}

RayHit Renderer::castRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d, TimeNs t_ns,
                         double pixel_angle, Terrain::Sampler& sampler) const {
  RayHit hit;
  castRays(o, &d, &pixel_angle, 1, t_ns, sampler, &hit);
  return hit;
}

namespace {

// The state of one ray's march over the height field (see castRays). The march is the loop
// "for each block along the ray: skip it, or step through it, looking at the bilinear cell at
// each step's end, until one holds the surface crossing, solved exactly", cut after every
// cell lookup into rounds, so that the lookups of several rays, independent of one another,
// overlap: a ray issues its lookup in one round and uses it in the next, after the other rays
// have issued theirs, so one lookup's latency (a dependent chain of address arithmetic, tile
// fetch and loads) hides behind the others' instead of adding up.
//
// Over one bilinear cell the surface is h = v00 + (v10 - v00) u + (v01 - v00) w + k u w (u, w
// the position in the cell), and u, w and z are linear in the ray parameter, so z - h is a
// quadratic in t: its first root in the cell is the exact crossing with the level's bilinear
// surface. In a block the ray first looks at the cell where it enters (a near-vertical ray
// usually meets the surface there), then at the cell at the end of each step (steps of
// march_step_texels texels or of march_step_pixels footprints); when a step's cell starts
// below the surface, false position narrows the bracket, each new point's cell solved
// exactly. (Looking at every cell crossed instead costs 25-60 % more on soil and leaves.)
struct March {
  enum State : int { kCell, kDone };
  Eigen::Vector3d d;
  double pixel_angle;
  double t_exit, dxy, stretch;
  double inv_dx, inv_dy, inv_dz, inv_dxy;  // 1 / d.x etc. (0 where the component is ~0)
  double best;  // nearest hit so far (boxes, max range)
  double tile_x0, tile_y0, tile_x1, tile_y1;  // tile already checked
  int tile_level;
  int guard;
  int state;
  int level;  // level of the current block
  double du, dw;    // cell coordinates per unit t at the block's level (d.x / texel, d.y / texel)
  double tu, tw;    // t per cell along x and y at that level (texel / d.x, texel / d.y; 0 if ~0)
  bool b_known;     // the bracket's far end is known to lie below the surface
  int iter;         // false-position rounds in this bracket
  double t_leave, nudge, dt;
  double a, fa, b, fb;  // bracket [a, b]: the ray above the surface at a (fa > 0 once known)
  double t_q;           // where the pending cell lookup was made
  Terrain::Sampler::Cell cell;  // the pending lookup
  double t_hit;
};

}  // namespace

void Renderer::castRays(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, const double* pixel_angles,
                        int n, TimeNs t_ns, Terrain::Sampler& sampler, RayHit* hits) const {
  const Scene& sc = *scene_;
  const Terrain& ground = *sc.ground;
  const double hmax = ground.maxHeight(), hmin = ground.minHeight();
  const bool flat = ground.isFlat();
  const double inv_tile_texels = 1.0 / ground.options().tile_texels;
  const int max_refine = options_.refine_iterations;
  const double march_step_texels = options_.march_step_texels, march_step_pixels = options_.march_step_pixels;
  constexpr int kPacket = 16;
  March m[kPacket];
  int active[kPacket];

  auto lookup = [&](March& s, double t) {
    s.t_q = t;
    sampler.heightCell(s.level, o.x() + t * s.d.x(), o.y() + t * s.d.y(), &s.cell);
  };
  // False position inside the bracket (kept strictly inside it).
  auto falsePosition = [](const March& s) {
    double c = (s.fa - s.fb) != 0.0 ? s.a + s.fa * (s.b - s.a) / (s.fa - s.fb) : 0.5 * (s.a + s.b);
    if (!(c > s.a && c < s.b)) c = 0.5 * (s.a + s.b);
    return c;
  };
  // March block by block from t: where the ray stays above a block's maximum height it skips
  // the block (whole tiles first, then blocks; a tile is looked at once, when the ray enters
  // it); in the first block that may hold the surface, it issues the lookup of the cell where
  // the ray enters (state kCell), or ends the march.
  auto walk = [&](March& s, double t) {
    const Eigen::Vector3d& d = s.d;
    for (; s.guard < 100000 && t < s.t_exit; ++s.guard) {
      const Eigen::Vector3d p = o + t * d;
      const double footprint = t * s.pixel_angle;
      const int level = static_cast<int>(sampler.levelFor(footprint));  // >= 0
      double bx0, by0, bx1, by1;
      const bool new_tile = !(p.x() >= s.tile_x0 && p.x() < s.tile_x1 && p.y() >= s.tile_y0 && p.y() < s.tile_y1) ||
                            level != s.tile_level;
      if (new_tile) {
        const double tmax = sampler.tileMax(level, p.x(), p.y(), &bx0, &by0, &bx1, &by1);
        if (p.z() > tmax) {
          double t_tile = s.t_exit;
          if (d.x() > 1e-15) t_tile = std::min(t_tile, t + (bx1 - p.x()) * s.inv_dx);
          if (d.x() < -1e-15) t_tile = std::min(t_tile, t + (bx0 - p.x()) * s.inv_dx);
          if (d.y() > 1e-15) t_tile = std::min(t_tile, t + (by1 - p.y()) * s.inv_dy);
          if (d.y() < -1e-15) t_tile = std::min(t_tile, t + (by0 - p.y()) * s.inv_dy);
          const double t_below_tile = (tmax - o.z()) * s.inv_dz;
          const double texel_t = (bx1 - bx0) * inv_tile_texels;
          const double nudge_t = s.dxy > 1e-12 ? 1e-4 * texel_t * s.inv_dxy : 1e-9;
          if (t_below_tile >= t_tile) {
            t = t_tile + nudge_t;
            continue;
          }
          if (t_below_tile > t) {
            // Down to the tile's maximum, still inside this tile: it need not be looked at
            // again unless the level changed on the way.
            t = t_below_tile;
            s.tile_x0 = bx0;
            s.tile_y0 = by0;
            s.tile_x1 = bx1;
            s.tile_y1 = by1;
            s.tile_level = level;
            continue;
          }
        }
        s.tile_x0 = bx0;
        s.tile_y0 = by0;
        s.tile_x1 = bx1;
        s.tile_y1 = by1;
        s.tile_level = level;
      }
      const double bmax = sampler.blockMax(level, p.x(), p.y(), &bx0, &by0, &bx1, &by1);
      double t_leave = s.t_exit;
      if (d.x() > 1e-15) t_leave = std::min(t_leave, t + (bx1 - p.x()) * s.inv_dx);
      if (d.x() < -1e-15) t_leave = std::min(t_leave, t + (bx0 - p.x()) * s.inv_dx);
      if (d.y() > 1e-15) t_leave = std::min(t_leave, t + (by1 - p.y()) * s.inv_dy);
      if (d.y() < -1e-15) t_leave = std::min(t_leave, t + (by0 - p.y()) * s.inv_dy);
      const double texel = (bx1 - bx0) * (1.0 / Terrain::kBlock);
      const double nudge = s.dxy > 1e-12 ? 1e-4 * texel * s.inv_dxy : 1e-9;
      double t0 = t;
      if (p.z() > bmax) {
        const double t_below = (bmax - o.z()) * s.inv_dz;
        if (t_below >= t_leave) {  // above everything in this block
          t = t_leave + nudge;
          continue;
        }
        t0 = t_below;
      }
      if (!(t0 < t_leave)) {
        t = t_leave + nudge;
        continue;
      }
      // Steps of a few texels or of the sub-sample's footprint (stretched along the ray at
      // grazing incidence).
      const double step_m = std::max(march_step_texels * texel, march_step_pixels * footprint * s.stretch);
      s.dt = s.dxy > 1e-12 ? std::max(step_m * s.inv_dxy, 1e-9) : t_leave - t0;
      s.level = level;
      s.t_leave = t_leave;
      s.nudge = nudge;
      s.du = d.x() / texel;
      s.dw = d.y() / texel;
      s.tu = texel * s.inv_dx;
      s.tw = texel * s.inv_dy;
      // The first lookup is the cell where the ray enters: it gives the value at t0 (or the
      // crossing, when it lies in that cell).
      s.a = t0;
      s.fa = 1.0;  // not known yet: the cell at a gives it
      s.b = std::min(t_leave, t0 + s.dt);
      s.b_known = false;
      s.iter = 0;
      lookup(s, std::min(t0 + nudge, 0.5 * (t0 + s.b)));
      s.state = March::kCell;
      return;
    }
    s.state = March::kDone;
  };
  // No crossing up to a, the bracket's far end not known to be below the surface: look at
  // the step's end, or step on, or leave the block.
  auto moveOn = [&](March& s) {
    if (s.a < s.b - 1e-12 * (1.0 + s.b)) {
      lookup(s, s.b);
      return;
    }
    if (s.b >= s.t_leave) {
      ++s.guard;
      walk(s, s.t_leave + s.nudge);
      return;
    }
    s.a = s.b;
    s.b = std::min(s.t_leave, s.a + s.dt);
    lookup(s, s.b);
  };
  // The pending cell lookup came back: solve z - h = 0 over the part of the bracket [a, b]
  // inside that cell, then finish, narrow the bracket, step on, or leave the block.
  auto cellDone = [&](March& s) {
    if (++s.guard > 100000) {  // cannot happen with finite input; a miss rather than a hang
      s.state = March::kDone;
      return;
    }
    const Terrain::Sampler::Cell& c = s.cell;
    const double du = s.du, dw = s.dw;
    // The cell's extent along the ray, relative to t_q, cut to the bracket.
    double lo = s.a - s.t_q, hi = s.b - s.t_q;
    if (s.tu > 0.0) {
      lo = std::max(lo, -c.u * s.tu);
      hi = std::min(hi, (1.0 - c.u) * s.tu);
    } else if (s.tu < 0.0) {
      lo = std::max(lo, (1.0 - c.u) * s.tu);
      hi = std::min(hi, -c.u * s.tu);
    }
    if (s.tw > 0.0) {
      lo = std::max(lo, -c.w * s.tw);
      hi = std::min(hi, (1.0 - c.w) * s.tw);
    } else if (s.tw < 0.0) {
      lo = std::max(lo, (1.0 - c.w) * s.tw);
      hi = std::min(hi, -c.w * s.tw);
    }
    if (hi < lo) hi = lo;  // rounding at a cell corner
    // Quick test: the ray (descending) stays above the cell's highest corner, which bounds
    // the bilinear surface over it: no crossing here.
    const float cmax = std::max(std::max(c.v00, c.v10), std::max(c.v01, c.v11));
    if (o.z() + (s.t_q + hi) * s.d.z() > static_cast<double>(cmax) && !s.b_known) {
      s.a = s.t_q + std::max(hi, 0.0);
      s.fa = o.z() + s.a * s.d.z() - static_cast<double>(cmax);  // a lower bound: > 0
      moveOn(s);
      return;
    }
    const double e10 = static_cast<double>(c.v10) - static_cast<double>(c.v00);
    const double e01 = static_cast<double>(c.v01) - static_cast<double>(c.v00);
    const double k = static_cast<double>(c.v00) - static_cast<double>(c.v10) - static_cast<double>(c.v01) +
                     static_cast<double>(c.v11);
    const double h_q = static_cast<double>(c.v00) + e10 * c.u + e01 * c.w + k * c.u * c.w;
    // z - h = f0 + f1 tau + f2 tau^2, tau = t - t_q.
    const double f0 = o.z() + s.t_q * s.d.z() - h_q;
    const double f1 = s.d.z() - (e10 + k * c.w) * du - (e01 + k * c.u) * dw;
    const double f2 = -k * du * dw;
    auto fq = [&](double tau) { return f0 + tau * (f1 + tau * f2); };
    const double f_lo = fq(lo), f_hi = fq(hi);
    const bool cell_starts_late = lo > s.a - s.t_q;
    if (cell_starts_late && f_lo <= 0.0) {
      // The crossing lies before this cell, between a and the cell's start: narrow to it.
      s.b = s.t_q + lo;
      s.fb = f_lo;
      s.b_known = true;
      if (++s.iter > max_refine) {
        s.t_hit = s.b;
        s.state = March::kDone;
        return;
      }
      lookup(s, falsePosition(s));
      return;
    }
    // The first root in [lo, hi], if any.
    double r_hi = hi;
    bool root = false;
    if (f_lo <= 0.0) {
      s.t_hit = s.t_q + lo;
      s.state = March::kDone;
      return;
    }
    if (f_hi <= 0.0) {
      root = true;
    } else if (f2 > 0.0) {  // convex: may dip below zero inside the cell
      const double tv = -f1 / (2.0 * f2);
      if (tv > lo && tv < hi && fq(tv) <= 0.0) {
        root = true;
        r_hi = tv;
      }
    }
    if (root) {
      // f(lo) > 0 >= f(r_hi): one root in between.
      const double f_r = fq(r_hi);
      double tau = lo + f_lo * (r_hi - lo) / (f_lo - f_r);  // linear: exact when f2 = 0
      if (std::fabs(f2) * (r_hi - lo) * (r_hi - lo) > 1e-9 * (std::fabs(f_lo) + std::fabs(f_r))) {
        const double disc = std::max(0.0, f1 * f1 - 4.0 * f2 * f0);
        const double q = -0.5 * (f1 + std::copysign(std::sqrt(disc), f1));
        const double r1 = q / f2, r2 = q != 0.0 ? f0 / q : r1;
        const double slack = 1e-9 * (r_hi - lo) + 1e-15;
        double best_r = kInf;
        if (r1 >= lo - slack && r1 <= r_hi + slack) best_r = r1;
        if (r2 >= lo - slack && r2 <= r_hi + slack) best_r = std::min(best_r, r2);
        if (best_r < kInf) tau = std::clamp(best_r, lo, r_hi);
      }
      s.t_hit = s.t_q + tau;
      s.state = March::kDone;
      return;
    }
    // No crossing in this cell: the ray is above the surface at the cell's end (and at t_q,
    // which keeps the march moving when rounding puts the end a hair before it).
    s.a = s.t_q + std::max(hi, 0.0);
    s.fa = f_hi;
    if (s.b_known) {
      if (s.a >= s.b || ++s.iter > max_refine) {
        s.t_hit = s.b;
        s.state = March::kDone;
        return;
      }
      lookup(s, falsePosition(s));
      return;
    }
    moveOn(s);
  };

  for (int base = 0; base < n; base += kPacket) {
    const int count = std::min(kPacket, n - base);
    int n_active = 0;
    for (int k = 0; k < count; ++k) {
      const Eigen::Vector3d& d = dirs[base + k];
      RayHit& hit = hits[base + k];
      hit = RayHit();
      double best = sc.max_range_m;
      // Boxes (benches, objects).
      for (std::size_t b = 0; b < sc.boxes.size(); ++b) {
        const BoxObject& box = sc.boxes[b];
        const Eigen::Vector3d shift = box.velocity_w * nsToSeconds(t_ns - box.t_ref_ns);
        int axis = -1;
        const double t = intersectBox(o, d, box.min_w + shift, box.max_w + shift, &axis);
        if (t < best) {
          best = t;
          hit.what = RayHit::What::kBox;
          hit.box = static_cast<int>(b);
        }
      }
      March& s = m[k];
      s.best = best;
      s.state = March::kDone;
      s.t_hit = -1.0;
      if (d.z() < -1e-12) {
        if (flat) {
          const double t = (ground.flatHeight() - o.z()) / d.z();
          if (t > 0.0 && t < best) s.t_hit = t;
        } else {
          const double t_enter = std::max(0.0, (hmax - o.z()) / d.z());
          const double t_exit = std::min(best, (hmin - o.z()) / d.z());
          if (t_enter < t_exit) {
            s.d = d;
            s.pixel_angle = pixel_angles[base + k];
            s.t_exit = t_exit;
            s.dxy = std::sqrt(d.x() * d.x() + d.y() * d.y());  // |d| = 1: no overflow
            s.inv_dx = std::fabs(d.x()) > 1e-15 ? 1.0 / d.x() : 0.0;
            s.inv_dy = std::fabs(d.y()) > 1e-15 ? 1.0 / d.y() : 0.0;
            s.inv_dz = 1.0 / d.z();  // d.z < -1e-12 here
            s.inv_dxy = s.dxy > 1e-12 ? 1.0 / s.dxy : 0.0;
            s.stretch = 1.0 / std::max(-d.z(), 0.05);
            s.tile_x0 = s.tile_y0 = 0;
            s.tile_x1 = s.tile_y1 = -1;
            s.tile_level = -1;
            s.guard = 0;
            walk(s, t_enter);
            if (s.state != March::kDone) active[n_active++] = k;
          }
        }
      }
    }

    // Round by round: each active ray uses the cell it looked up in the last round and issues
    // its next lookup.
    while (n_active > 0) {
      int still = 0;
      for (int i = 0; i < n_active; ++i) {
        March& s = m[active[i]];
        cellDone(s);
        if (s.state != March::kDone) active[still++] = active[i];
      }
      n_active = still;
    }

    for (int k = 0; k < count; ++k) {
      const March& s = m[k];
      RayHit& hit = hits[base + k];
      double best = s.best;
      if (s.t_hit >= 0.0 && s.t_hit < best) {
        best = s.t_hit;
        hit.what = RayHit::What::kGround;
        hit.box = -1;
      }
      if (hit.what != RayHit::What::kNothing) {
        hit.range = best;
        hit.p_w = o + best * dirs[base + k];
      }
    }
  }
}

// Flat ground, no boxes: the image row v, each sub-sample a ray-plane intersection and one
// trilinear albedo lookup, lit by irradiance(x, y). Kept apart from renderRows so that the
// compiler keeps its few constants in registers (inside renderRows they spilled to the stack;
// hence noinline).
template <class Irradiance>
[[gnu::noinline]] void Renderer::renderFlatRow(const Eigen::Matrix3d& R, const Eigen::Vector3d& o, int v,
                             Terrain::Sampler& sampler, const Irradiance& irradiance, float* dst) const {
  const Scene& sc = *scene_;
  const int ss = options_.supersampling;
  const int nss = ss * ss;
  const int W = camera_.width;
  const double inv_n = 1.0 / nss;
  const double sky = sc.light.sky, max_range = sc.max_range_m;
  const double dz0 = sc.ground->flatHeight() - o.z();
  const double r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2),
               r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
  const double ox = o.x(), oy = o.y();
  const std::size_t pix0 = static_cast<std::size_t>(v) * W;
  const Eigen::Vector3f* rays = &rays_s_[pix0 * nss];
  const float* angles = &pixel_angle_[pix0];
  // Per pixel, first all sub-samples' ground points, then their lookups: the lookups'
  // loads, independent of one another, then overlap.
  constexpr int kMaxSub = 64;  // supersampling <= 8 (RenderOptions::Check)
  double gx[kMaxSub], gy[kMaxSub];
  for (int u = 0; u < W; ++u, rays += nss) {
    double sum = 0.0;
    int n = 0;
    double t_first = 0.0, dz_first = -1.0;
    for (int k = 0; k < nss; ++k) {
      const double rx = rays[k].x(), ry = rays[k].y(), rz = rays[k].z();
      if (std::isnan(rz)) continue;  // outside the lens model: black
      const double dz = r20 * rx + r21 * ry + r22 * rz;
      const double t = dz < -1e-12 ? dz0 / dz : -1.0;
      if (!(t > 0.0 && t <= max_range)) {
        sum += sky;
        continue;
      }
      if (n == 0) {
        t_first = t;
        dz_first = dz;
      }
      gx[n] = ox + t * (r00 * rx + r01 * ry + r02 * rz);
      gy[n] = oy + t * (r10 * rx + r11 * ry + r12 * rz);
      ++n;
    }
    if (n > 0) {
      // The sub-samples of a pixel share the mip levels of the first one that hits the
      // ground (their footprints differ by well under 1 %).
      const Terrain::Sampler::Lod lod =
          sampler.lodFor(t_first * static_cast<double>(angles[u]) / std::sqrt(std::max(-dz_first, 1e-3)));
      for (int k = 0; k < n; ++k) sum += static_cast<double>(sampler.albedo(gx[k], gy[k], lod)) * irradiance(gx[k], gy[k]);
    }
    dst[u] = static_cast<float>(sum * inv_n);
  }
}

void Renderer::renderRows(const SE3d& T_w_b, TimeNs t_ns, int row0, int row1, cv::Mat& out) const {
  const Scene& sc = *scene_;
  const Terrain& ground = *sc.ground;
  const SE3d T_w_s = T_w_b * T_BS_;
  const Eigen::Matrix3d R = T_w_s.rotation();
  const Eigen::Vector3d o = T_w_s.translation();
  const Eigen::Vector3d to_sun = sc.light.to_sun_w.normalized();
  const int ss = options_.supersampling;
  const int W = camera_.width;
  const double inv_n = 1.0 / (ss * ss);
  const bool flat = ground.isFlat() && sc.boxes.empty();
  const double h0 = ground.flatHeight();
  Terrain::Sampler sampler(ground);
  // One texture sampler per textured box, made on first use (benches: half the image).
  std::vector<std::unique_ptr<Terrain::Sampler>> box_samplers(sc.boxes.size());

  // Shadow casters in the world frame at this time.
  struct Caster {
    Eigen::Vector2d c;
    Eigen::Matrix2d R_w_c;  // rectangle axes in the world
    Eigen::Vector2d half;
    double height, transmittance, penumbra;
  };
  std::vector<Caster> casters;
  for (const ShadowCaster& s : sc.shadows) {
    const double dt = nsToSeconds(t_ns - s.t_ref_ns);
    Eigen::Vector2d c = s.centre + s.velocity * dt;
    Eigen::Matrix2d Rc;
    Rc << std::cos(s.yaw), -std::sin(s.yaw), std::sin(s.yaw), std::cos(s.yaw);
    if (s.frame == ShadowCaster::Frame::kBody) {
      const Eigen::Matrix3d Rb = T_w_b.rotation();
      const Eigen::Vector3d cw = T_w_b * Eigen::Vector3d(c.x(), c.y(), 0.0);
      c = cw.head<2>();
      const double yaw_b = T_w_b.yaw();
      Eigen::Matrix2d Rb2;
      Rb2 << std::cos(yaw_b), -std::sin(yaw_b), std::sin(yaw_b), std::cos(yaw_b);
      Rc = Rb2 * Rc;
      (void)Rb;
    }
    casters.push_back({c, Rc, s.half_size, s.height_m, s.transmittance, s.penumbra_m});
  }
  auto sunVisibility = [&](const Eigen::Vector3d& p) {
    double vis = 1.0;
    if (to_sun.z() <= 1e-6) return vis;
    for (const Caster& c : casters) {
      const double s = (c.height - p.z()) / to_sun.z();
      if (s <= 0.0) continue;
      const Eigen::Vector2d q = c.R_w_c.transpose() * (p.head<2>() + s * to_sun.head<2>() - c.c);
      // Signed distance outside the rectangle (negative inside).
      const Eigen::Vector2d e = q.cwiseAbs() - c.half;
      const double outside = Eigen::Vector2d(std::max(e.x(), 0.0), std::max(e.y(), 0.0)).norm() +
                             std::min(std::max(e.x(), e.y()), 0.0);
      const double cover = 1.0 - smoothstep(-0.5 * c.penumbra, 0.5 * c.penumbra, outside);
      vis *= 1.0 - (1.0 - c.transmittance) * cover;
    }
    return vis;
  };
  // Irradiance of flat ground: from the sun (before shadows) and in all.
  const double sun_irradiance = sc.light.sun * std::max(0.0, to_sun.z());
  const double flat_irradiance = sc.light.ambient + sun_irradiance;

  // Shades a ray's hit.
  auto shade = [&](const Eigen::Vector3d& d, const RayHit& hit, double pixel_angle) {
    if (hit.what == RayHit::What::kNothing) return sc.light.sky;
    const Eigen::Vector3d& p = hit.p_w;
    Eigen::Vector3d n;
    double albedo;
    if (hit.what == RayHit::What::kGround) {
      const double cos0 = std::max(-d.z(), 1e-3);
      const double footprint = hit.range * pixel_angle / std::sqrt(cos0);
      n = sampler.normal(p.x(), p.y(), std::max(footprint, ground.finestTexel()));
      const double cos_inc = std::max(std::fabs(n.dot(d)), 1e-3);
      albedo = sampler.albedo(p.x(), p.y(), hit.range * pixel_angle / std::sqrt(cos_inc));
    } else {
      const BoxObject& box = sc.boxes[static_cast<std::size_t>(hit.box)];
      const Eigen::Vector3d shift = box.velocity_w * nsToSeconds(t_ns - box.t_ref_ns);
      const Eigen::Vector3d lo = box.min_w + shift, hi = box.max_w + shift;
      // Face normal: the axis whose face the point lies on.
      int axis = 0;
      double best = kInf;
      for (int a = 0; a < 3; ++a) {
        const double dl = std::fabs(p[a] - lo[a]), dh = std::fabs(p[a] - hi[a]);
        if (dl < best) { best = dl; axis = a; n = Eigen::Vector3d::Zero(); n[a] = -1.0; }
        if (dh < best) { best = dh; axis = a; n = Eigen::Vector3d::Zero(); n[a] = 1.0; }
      }
      albedo = box.albedo;
      if (box.texture) {
        auto& face_ptr = box_samplers[static_cast<std::size_t>(hit.box)];
        if (!face_ptr) face_ptr = std::make_unique<Terrain::Sampler>(*box.texture);
        Terrain::Sampler& face = *face_ptr;
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        const double cos_inc = std::max(std::fabs(n.dot(d)), 1e-3);
        albedo *= static_cast<double>(face.albedo(p[a1] - lo[a1], p[a2] - lo[a2] + 17.0 * axis, hit.range * pixel_angle / std::sqrt(cos_inc)));
      }
    }
    const double irr = sc.light.ambient + sc.light.sun * std::max(0.0, n.dot(to_sun)) * sunVisibility(p);
    return albedo * irr;
  };

  // Pixels are cast in groups whose sub-sample rays march together (castRays).
  const int nss = ss * ss;
  const int group = std::max(1, 16 / nss);
  std::vector<Eigen::Vector3d> dirs(static_cast<std::size_t>(group * nss));
  std::vector<double> angles(dirs.size());
  std::vector<RayHit> hits(dirs.size());
  std::vector<int> first(static_cast<std::size_t>(group + 1));

  for (int v = row0; v < row1; ++v) {
    float* dst = out.ptr<float>(v);
    if (flat) {
      if (casters.empty()) {
        renderFlatRow(R, o, v, sampler, [flat_irradiance](double, double) { return flat_irradiance; }, dst);
      } else {
        renderFlatRow(R, o, v, sampler, [&](double x, double y) {
          return sc.light.ambient + sun_irradiance * sunVisibility({x, y, h0});
        }, dst);
      }
      continue;
    }
    for (int u0 = 0; u0 < W; u0 += group) {
      const int u1 = std::min(W, u0 + group);
      int n = 0;
      for (int u = u0; u < u1; ++u) {
        const std::size_t pix = static_cast<std::size_t>(v) * W + u;
        const Eigen::Vector3f* rays = &rays_s_[pix * nss];
        first[static_cast<std::size_t>(u - u0)] = n;
        for (int k = 0; k < nss; ++k) {
          const Eigen::Vector3f& r = rays[k];
          if (std::isnan(r.z())) continue;  // outside the lens model: black
          dirs[static_cast<std::size_t>(n)] = R * r.cast<double>();
          angles[static_cast<std::size_t>(n)] = pixel_angle_[pix];
          ++n;
        }
      }
      first[static_cast<std::size_t>(u1 - u0)] = n;
      castRays(o, dirs.data(), angles.data(), n, t_ns, sampler, hits.data());
      for (int u = u0; u < u1; ++u) {
        double sum = 0.0;
        for (int k = first[static_cast<std::size_t>(u - u0)]; k < first[static_cast<std::size_t>(u - u0 + 1)]; ++k)
          sum += shade(dirs[static_cast<std::size_t>(k)], hits[static_cast<std::size_t>(k)],
                       angles[static_cast<std::size_t>(k)]);
        dst[u] = static_cast<float>(sum * inv_n);
      }
    }
  }
}

cv::Mat Renderer::renderRadiance(const SE3d& T_w_b, TimeNs t_ns) const {
  cv::Mat out(camera_.height, camera_.width, CV_32FC1, cv::Scalar(0));
  const int threads = std::min(options_.threads, camera_.height);
  if (threads <= 1) {
    renderRows(T_w_b, t_ns, 0, camera_.height, out);
    return out;
  }
  std::vector<std::thread> pool;
  // Interleaved bands of rows balance the load (the horizon is cheap, the near ground not).
  const int band = 16;
  std::atomic<int> next{0};
  for (int i = 0; i < threads; ++i) {
    pool.emplace_back([&] {
      for (int b = next.fetch_add(1); b * band < camera_.height; b = next.fetch_add(1))
        renderRows(T_w_b, t_ns, b * band, std::min(camera_.height, (b + 1) * band), out);
    });
  }
  for (auto& t : pool) t.join();
  return out;
}

cv::Mat Renderer::renderRadianceBlurred(const std::vector<SE3d>& T_w_b, const std::vector<TimeNs>& t_ns) const {
  AGRIVO_CHECK(!T_w_b.empty() && T_w_b.size() == t_ns.size(), "one time stamp per pose");
  cv::Mat acc = renderRadiance(T_w_b[0], t_ns[0]);
  for (std::size_t i = 1; i < T_w_b.size(); ++i) acc += renderRadiance(T_w_b[i], t_ns[i]);
  acc *= 1.0 / static_cast<double>(T_w_b.size());
  return acc;
}

}  // namespace agrivo::sim
