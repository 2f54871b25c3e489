#include "agrivo/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <atomic>
#include <thread>

#include <fmt/format.h>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"
#include "agrivo/sim/flat_row_packets.h"
#include "agrivo/sim/ground_row_packets.h"

namespace agrivo::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rays cast together: the sub-sample rays of a group of pixels (64 of them at 2x2) go to the
// march (Terrain::Sampler::firstHits) in one call, one of its chunks, and are shaded together.
// A larger group pays each call's fixed costs less often, and the march packs the rays its
// packets leave (at a tile's edge, a coarser level) again among more of them: with 256 rather
// than 64, the tilted camera's sand and gravel frames took 0.96-0.97 of the time in five
// alternating rounds and about the same in three others, the same images
// (docs/simulator_speed_log.md). A pixel has at most 64 sub-samples (supersampling <= 8,
// RenderOptions::Check), so a group holds at least four pixels.
constexpr int kRayGroup = Terrain::Sampler::kHitsChunk;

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

// The unit normal of the surface a ray met, from its height gradient there: by one square root
// and one division (normalized() divides each component).
inline Eigen::Vector3d unitNormal(const Terrain::Sampler::SurfaceHit& g) {
  const double inv_len = 1.0 / std::sqrt(g.dzdx * g.dzdx + g.dzdy * g.dzdy + 1.0);
  return Eigen::Vector3d(-g.dzdx * inv_len, -g.dzdy * inv_len, inv_len);
}

// The ground's albedo where the ray along d met it at p, range t, through a sub-sample of
// angle `angle`, surface normal n: the texture filtered over the sub-sample's footprint there,
// t * angle / sqrt(cos i) on a side at incidence cos i.
inline double groundAlbedo(Terrain::Sampler& sampler, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                           const Eigen::Vector3d& d, double t, double angle) {
  const double cos_inc = std::max(std::fabs(n.dot(d)), 1e-3);
  const Terrain::Sampler::Lod lod = sampler.lodFor(t * angle / std::sqrt(cos_inc));
  float a;
  sampler.albedos(&p.x(), &p.y(), 1, lod, &a);
  return a;
}

}  // namespace

bool RenderOptions::Check(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (supersampling < 1 || supersampling > 8) return fail("supersampling must be in [1, 8]");
  if (threads < 1 || threads > 256) return fail("threads must be in [1, 256]");
  if (packet_lanes != 4 && packet_lanes != 8) return fail("packet_lanes must be 4 or 8");
  if (!(relief_footprint_scale >= 1.0 / 16.0 && relief_footprint_scale <= 16.0))
    return fail("relief_footprint_scale must be in [1/16, 16]");
  if (!(raster.max_vertices_per_sample > 0.0)) return fail("raster.max_vertices_per_sample must be > 0");
  if (!(raster.min_fraction >= 0.0 && raster.min_fraction <= 1.0))
    return fail("raster.min_fraction must be in [0, 1]");
  if (!(raster.min_fraction_long >= 0.0 && raster.min_fraction_long <= 1.0))
    return fail("raster.min_fraction_long must be in [0, 1]");
  if (!(raster.long_march_cells >= 0.0)) return fail("raster.long_march_cells must be >= 0");
  if (!(raster.max_box_samples_per_sample > 0.0)) return fail("raster.max_box_samples_per_sample must be > 0");
  if (raster.widest_lanes != 8 && raster.widest_lanes != 16) return fail("raster.widest_lanes must be 8 or 16");
  return true;
}

bool Renderer::frameFits(const Camera& camera, int supersampling, std::string* why) {
  const double sub_samples =
      static_cast<double>(camera.width) * camera.height * supersampling * static_cast<double>(supersampling);
  if (sub_samples <= kMaxSubSamples) return true;
  if (why)
    *why = fmt::format("{}x{} px at {}x{} super-sampling is {:.0f} sub-samples a frame, more than the {:.0f} a "
                       "renderer takes",
                       camera.width, camera.height, supersampling, supersampling, sub_samples, kMaxSubSamples);
  return false;
}

Renderer::Renderer(std::shared_ptr<const Scene> scene, Camera camera, SE3d T_BS, RenderOptions options)
    : scene_(std::move(scene)), camera_(std::move(camera)), T_BS_(T_BS), options_(options) {
  AGRIVO_CHECK(scene_ && scene_->ground, "Renderer needs a scene with a ground terrain");
  std::string why;
  if (!camera_.isValid(&why)) throw InvalidArgument("Renderer: invalid camera: " + why);
  if (!options_.Check(&why)) throw InvalidArgument("RenderOptions: " + why);
  if (!frameFits(camera_, options_.supersampling, &why)) throw InvalidArgument("Renderer: " + why);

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
          else {
            rays_s_[k] = Eigen::Vector3f(nan, nan, nan);
            all_rays_valid_ = false;
          }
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

void Renderer::castRays(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, const double* pixel_angles, int n,
                        TimeNs t_ns, Terrain::Sampler& sampler, RayHit* hits, const GroundRaster* raster,
                        const std::size_t* samples) const {
  const Scene& sc = *scene_;
  constexpr int kChunk = kRayGroup;
  double t1[kChunk], best[kChunk], footprint_angle[kChunk];
  Terrain::Sampler::SurfaceHit g[kChunk];
  for (int base = 0; base < n; base += kChunk) {
    const int m = std::min(kChunk, n - base);
    for (int k = 0; k < m; ++k) {
      const Eigen::Vector3d& d = dirs[base + k];
      RayHit& hit = hits[base + k];
      hit = RayHit();
      best[k] = sc.max_range_m;
      // Boxes (benches, objects).
      for (std::size_t b = 0; b < sc.boxes.size(); ++b) {
        const BoxObject& box = sc.boxes[b];
        const Eigen::Vector3d shift = box.velocity_w * nsToSeconds(t_ns - box.t_ref_ns);
        int axis = -1;
        const double t = intersectBox(o, d, box.min_w + shift, box.max_w + shift, &axis);
        if (t < best[k]) {
          best[k] = t;
          hit.what = RayHit::What::kBox;
          hit.box = static_cast<int>(b);
        }
      }
      // The ground, up to the nearest box (an empty range for rays that do not descend; the
      // march keeps to where the ray is between the ground's highest and lowest points).
      // Its relief is marched at the level of the footprint the texture gets on flat ground
      // (see shade in renderRows): a sub-sample seen at incidence cos i covers t * angle /
      // sqrt(cos i) on a side, and relief finer than that is not resolved by it either.
      footprint_angle[k] = pixel_angles[base + k] / std::sqrt(std::max(-d.z(), 1e-3));
      t1[k] = d.z() < -1e-12 ? best[k] : -1.0;
    }
    groundHits(o, dirs + base, footprint_angle, t1, m, sampler, raster, samples ? samples + base : nullptr, g);
    for (int k = 0; k < m; ++k) {
      RayHit& hit = hits[base + k];
      if (g[k].t > 0.0 && g[k].t < best[k]) {
        best[k] = g[k].t;
        hit.what = RayHit::What::kGround;
        hit.box = -1;
        hit.n_w = unitNormal(g[k]);
      }
      if (hit.what != RayHit::What::kNothing) {
        hit.range = best[k];
        hit.p_w = o + best[k] * dirs[base + k];
      }
    }
  }
}

void Renderer::groundHits(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, const double* footprint_angles,
                          const double* t1s, int n, Terrain::Sampler& sampler, const GroundRaster* raster,
                          const std::size_t* samples, Terrain::Sampler::SurfaceHit* g) const {
  constexpr int kChunk = kRayGroup;
  static const double kZeros[kChunk] = {};  // every range starts at 0
  // The rays the raster leaves, gathered for the march.
  Eigen::Vector3d m_dirs[kChunk];
  double m_t1[kChunk], m_angle[kChunk];
  Terrain::Sampler::SurfaceHit m_g[kChunk];
  int m_index[kChunk];
  const double scale = options_.relief_footprint_scale;
  double scaled[kChunk];
  for (int base = 0; base < n; base += kChunk) {
    const int m = std::min(kChunk, n - base);
    const double* angles = footprint_angles + base;  // the chunk's, times the relief's scale
    if (scale != 1.0) {
      for (int k = 0; k < m; ++k) scaled[k] = angles[k] * scale;
      angles = scaled;
    }
    bool any_cell = false;
    for (int k = 0; raster && k < m && !any_cell; ++k) any_cell = raster->hasCell(samples[base + k]);
    if (!any_cell) {
      sampler.firstHits(o, dirs + base, m, kZeros, t1s + base, angles, g + base);
      continue;
    }
    // t1 <= t0 = 0: an empty range (a ray that does not descend).
    const int marched = raster->hits(samples + base, dirs + base, angles, t1s + base, m, g + base, m_index);
    for (int i = 0; i < marched; ++i) {
      const int k = base + m_index[i];
      m_dirs[i] = dirs[k];
      m_t1[i] = t1s[k];
      m_angle[i] = angles[m_index[i]];
    }
    if (marched > 0) {
      sampler.firstHits(o, m_dirs, marched, kZeros, m_t1, m_angle, m_g);
      for (int i = 0; i < marched; ++i) g[base + m_index[i]] = m_g[i];
    }
  }
}

template <class SunVisibility>
[[gnu::noinline]] void Renderer::renderGroundRow(const Eigen::Matrix3d& R, const Eigen::Vector3d& o, int v,
                                                 Terrain::Sampler& sampler, const GroundRaster* raster,
                                                 const SunVisibility& sun_visibility, bool unshadowed,
                                                 float* dst) const {
  const Scene& sc = *scene_;
  const int ss = options_.supersampling;
  const int nss = ss * ss;
  const int W = camera_.width;
  const double inv_n = 1.0 / nss;
  const double sky = sc.light.sky, max_range = sc.max_range_m, ambient = sc.light.ambient, sun = sc.light.sun;
  const Eigen::Vector3d to_sun = sc.light.to_sun_w.normalized();
  // Pixels in groups of about kRayGroup rays, as renderRows casts them.
  constexpr int kChunk = kRayGroup;
  const int group = std::max(1, kChunk / nss);
  Eigen::Vector3d dirs[kChunk];
  double angle[kChunk], footprint_angle[kChunk], t1[kChunk];
  std::size_t samples[kChunk];
  Terrain::Sampler::SurfaceHit g[kChunk];
  int first[kChunk + 1];
  // The lights of a group's rays, as castRays and shade compute them (groundAlbedo), in two
  // passes: first each hit's point, irradiance and mip levels (hit[i]: its index among the
  // hits, -1 for none), then the albedos of all hits together (Terrain::Sampler::albedosEach).
  double irr[kChunk], px[kChunk], py[kChunk];
  Terrain::Sampler::Lod lods[kChunk];
  float albedo[kChunk];
  int hit[kChunk];
  auto shadeHits = [&](int n) {
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const double t = g[i].t;
      if (!(t > 0.0 && t < max_range)) {
        hit[i] = -1;
        continue;
      }
      const Eigen::Vector3d nrm = unitNormal(g[i]);
      const Eigen::Vector3d p = o + t * dirs[i];
      irr[i] = ambient + sun * std::max(0.0, nrm.dot(to_sun)) * sun_visibility(p);
      const double cos_inc = std::max(std::fabs(nrm.dot(dirs[i])), 1e-3);
      lods[m] = sampler.lodFor(t * angle[i] / std::sqrt(cos_inc));
      px[m] = p.x();
      py[m] = p.y();
      hit[i] = m++;
    }
    sampler.albedosEach(px, py, lods, m, albedo);
  };
  // The light of ray i (its hit, if any, lit).
  auto light = [&](int i) { return hit[i] < 0 ? sky : static_cast<double>(albedo[hit[i]]) * irr[i]; };
  // Ray i: as castRays sets it up.
  auto setUp = [&](int i, std::size_t pix, int k, const Eigen::Vector3f& r) {
    const Eigen::Vector3d d = R * r.cast<double>();
    dirs[i] = d;
    angle[i] = pixel_angle_[pix];
    samples[i] = pix * static_cast<std::size_t>(nss) + static_cast<std::size_t>(k);
    // The footprint angle of the march, and the range (none for a ray that does not descend).
    footprint_angle[i] = angle[i] / std::sqrt(std::max(-d.z(), 1e-3));
    t1[i] = d.z() < -1e-12 ? max_range : -1.0;
  };
  // Where the march finds the hits (no raster) and every sub-sample has a ray, the rays go by
  // sub-sample rows across the group's pixels: four consecutive rays (a packet of the march)
  // then lie in one image row, where they meet the ground at about one range and cross about as
  // many cells, rather than in a pixel's two rows (2-3 % fewer instructions). Where the raster
  // finds most of them, pixel by pixel (its tables are in that order).
  const bool by_rows = raster == nullptr && all_rays_valid_;
  // With 2x2 sub-samples, every one with a ray, and no shadows, the rays are set up and their
  // lights prepared four at a time in vector lanes where the CPU can (ground_row_packets.h:
  // the same values), in either order; otherwise one by one.
  const bool lanes = all_rays_valid_ && nss == 4 && unshadowed && options_.packet_march &&
                     Terrain::Sampler::packetMarchAvailable();
  GroundRowLanes row;
  Eigen::Vector3f cam_rays[kChunk];
  if (lanes) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) row.r[3 * i + j] = R(i, j);
    for (int i = 0; i < 3; ++i) {
      row.o[i] = o[i];
      row.to_sun[i] = to_sun[i];
    }
    row.max_range = max_range;
    row.ambient = ambient;
    row.sun = sun;
  }
  const std::size_t pix0 = static_cast<std::size_t>(v) * W;
  for (int u0 = 0; u0 < W; u0 += group) {
    const int u1 = std::min(W, u0 + group);
    const int row_rays = (u1 - u0) * ss;  // rays of one sub-sample row of the group (by_rows)
    int n = 0;
    if (lanes && by_rows) {
      for (int sy = 0; sy < ss; ++sy)
        for (int u = u0; u < u1; ++u) {
          const std::size_t pix = pix0 + static_cast<std::size_t>(u);
          for (int sx = 0; sx < ss; ++sx, ++n) {
            cam_rays[n] = rays_s_[pix * nss + sy * ss + sx];
            angle[n] = pixel_angle_[pix];
          }
        }
      // (samples[] is left unset: groundHits reads it only with a raster, and the rows go by
      // sub-sample rows only without one.)
      setUpRaysLanes(row, cam_rays, angle, n, dirs, footprint_angle, t1, sampler.packetLanes());
    } else if (lanes) {
      // Pixel by pixel, for the raster (every sub-sample has a ray).
      for (int u = u0; u < u1; ++u) {
        const std::size_t pix = pix0 + static_cast<std::size_t>(u);
        first[u - u0] = n;
        for (int k = 0; k < nss; ++k, ++n) {
          cam_rays[n] = rays_s_[pix * nss + k];
          angle[n] = pixel_angle_[pix];
          samples[n] = pix * static_cast<std::size_t>(nss) + static_cast<std::size_t>(k);
        }
      }
      first[u1 - u0] = n;
      setUpRaysLanes(row, cam_rays, angle, n, dirs, footprint_angle, t1, sampler.packetLanes());
    } else if (by_rows) {
      for (int sy = 0; sy < ss; ++sy)
        for (int u = u0; u < u1; ++u) {
          const std::size_t pix = pix0 + static_cast<std::size_t>(u);
          for (int sx = 0; sx < ss; ++sx, ++n) setUp(n, pix, sy * ss + sx, rays_s_[pix * nss + sy * ss + sx]);
        }
    } else {
      for (int u = u0; u < u1; ++u) {
        const std::size_t pix = pix0 + static_cast<std::size_t>(u);
        first[u - u0] = n;
        for (int k = 0; k < nss; ++k) {
          const Eigen::Vector3f& r = rays_s_[pix * nss + k];
          if (std::isnan(r.z())) continue;  // outside the lens model: black
          setUp(n++, pix, k, r);
        }
      }
      first[u1 - u0] = n;
    }
    groundHits(o, dirs, footprint_angle, t1, n, sampler, raster, samples, g);
    if (lanes)
      sampler.albedosEach(px, py, lods, shadeHitsLanes(row, g, dirs, angle, n, sampler, hit, irr, px, py, lods), albedo);
    else
      shadeHits(n);
    for (int u = u0; u < u1; ++u) {
      // The sub-samples in the order castRays and shade sum them.
      double sum = 0.0;
      if (by_rows) {
        for (int sy = 0; sy < ss; ++sy)
          for (int sx = 0; sx < ss; ++sx) sum += light(sy * row_rays + (u - u0) * ss + sx);
      } else {
        for (int i = first[u - u0]; i < first[u - u0 + 1]; ++i) sum += light(i);
      }
      dst[u] = static_cast<float>(sum * inv_n);
    }
  }
}

// Flat ground, no boxes: the image row v, each sub-sample a ray-plane intersection and one
// trilinear albedo lookup, lit by irradiance(x, y). Kept apart from renderRows so that the
// compiler keeps its few constants in registers (inside renderRows they spilled to the stack;
// hence noinline).
template <class Irradiance>
[[gnu::noinline]] void Renderer::renderFlatRow(const Eigen::Matrix3d& R, const Eigen::Vector3d& o, int v,
                             Terrain::Sampler& sampler, const Irradiance& irradiance, double constant_irradiance,
                             int* left, float* dst) const {
  const Scene& sc = *scene_;
  const int ss = options_.supersampling;
  const int nss = ss * ss;
  const int W = camera_.width;
  const double inv_n = 1.0 / nss;
  const double sky = sc.light.sky, max_range = sc.max_range_m;
  const double dz0 = sc.ground->flatHeight() - o.z();
  const double r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2), r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2),
               r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
  // The first two rows of R by columns, and o's x and y, as 2-vectors (GCC's generic vectors).
  typedef double Double2 __attribute__((vector_size(16)));
  const Double2 r_x0 = {r00, r10}, r_x1 = {r01, r11}, r_x2 = {r02, r12}, o_xy = {o.x(), o.y()};
  const std::size_t pix0 = static_cast<std::size_t>(v) * W;
  const Eigen::Vector3f* rays = &rays_s_[pix0 * nss];
  const float* angles = &pixel_angle_[pix0];
  // Per pixel, first all sub-samples' ground points, then their lookups: the lookups'
  // loads, independent of one another, then overlap.
  constexpr int kMaxSub = 64;  // supersampling <= 8 (RenderOptions::Check)
  double gx[kMaxSub], gy[kMaxSub];
  // A pixel whose sub-samples all meet the ground within range (all but those at the horizon
  // and the lens model's edge) has its ground points computed two sub-samples at a time, one
  // in each lane of 2-vectors, each lane doing the operations of the one-by-one loop below.
  typedef std::int64_t Int64x2 __attribute__((vector_size(16)));
  const bool in_pairs = nss % 2 == 0;
  const Double2 v_r00 = {r00, r00}, v_r01 = {r01, r01}, v_r02 = {r02, r02}, v_r10 = {r10, r10},
                v_r11 = {r11, r11}, v_r12 = {r12, r12}, v_r20 = {r20, r20}, v_r21 = {r21, r21},
                v_r22 = {r22, r22};
  const Double2 v_ox = {o.x(), o.x()}, v_oy = {o.y(), o.y()}, v_dz0 = {dz0, dz0};
  const Double2 v_descends = {-1e-12, -1e-12}, v_zero = {0.0, 0.0}, v_max_range = {max_range, max_range};
  // Pixel u (px: its sub-samples' rays).
  auto pixel = [&](int u, const Eigen::Vector3f* px) {
    double sum = 0.0;
    int n = 0;
    double t_first = 0.0, dz_first = -1.0;
    bool all_hit = in_pairs;
    for (int k = 0; all_hit && k < nss; k += 2) {
      const Eigen::Vector3f& p = px[k];
      const Eigen::Vector3f& q = px[k + 1];
      const Double2 rx = {p.x(), q.x()}, ry = {p.y(), q.y()}, rz = {p.z(), q.z()};
      const Double2 dz = v_r20 * rx + v_r21 * ry + v_r22 * rz;
      const Double2 t = v_dz0 / dz;
      // (A ray outside the lens model has NaN components: no hit.)
      const Int64x2 hit = (dz < v_descends) & (t > v_zero) & (t <= v_max_range);
      if (!(hit[0] & hit[1])) {
        all_hit = false;
        break;
      }
      const Double2 g_x = v_ox + t * ((v_r00 * rx + v_r01 * ry) + v_r02 * rz);
      const Double2 g_y = v_oy + t * ((v_r10 * rx + v_r11 * ry) + v_r12 * rz);
      std::memcpy(gx + k, &g_x, sizeof g_x);
      std::memcpy(gy + k, &g_y, sizeof g_y);
      if (k == 0) {
        t_first = t[0];
        dz_first = dz[0];
      }
    }
    if (all_hit) n = nss;
    for (int k = 0; !all_hit && k < nss; ++k) {
      const double rx = px[k].x(), ry = px[k].y(), rz = px[k].z();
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
      // x and y of the ground point together (the same operations as one by one).
      const Double2 g = o_xy + t * ((r_x0 * rx + r_x1 * ry) + r_x2 * rz);
      gx[n] = g[0];
      gy[n] = g[1];
      ++n;
    }
    if (n > 0) {
      // The sub-samples of a pixel share the mip levels of the first one that hits the
      // ground (their footprints differ by well under 1 %).
      const Terrain::Sampler::Lod lod =
          sampler.lodFor(t_first * static_cast<double>(angles[u]) / std::sqrt(std::max(-dz_first, 1e-3)));
      float a[kMaxSub];
      sampler.albedos(gx, gy, n, lod, a);
      for (int k = 0; k < n; ++k) sum += static_cast<double>(a[k]) * irradiance(gx[k], gy[k]);
    }
    dst[u] = static_cast<float>(sum * inv_n);
  };
  // With 2x2 sub-samples and the same light everywhere, the pixels whose four rays meet the
  // plane go four rays at a time in vector lanes where the CPU can (the same values); the
  // others, and every pixel elsewhere, one by one.
  if (nss == 4 && constant_irradiance >= 0.0 && options_.packet_march) {
    FlatRowLanes lanes;
    lanes.rays = rays;
    lanes.angles = angles;
    lanes.width = W;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) lanes.r[3 * i + j] = R(i, j);
    lanes.ox = o.x();
    lanes.oy = o.y();
    lanes.dz0 = dz0;
    lanes.max_range = max_range;
    lanes.irradiance = constant_irradiance;
    lanes.inv_n = inv_n;
    const int n_left = renderFlatRowLanes(lanes, sampler, dst, left);
    if (n_left >= 0) {
      for (int i = 0; i < n_left; ++i) pixel(left[i], rays + static_cast<std::size_t>(left[i]) * nss);
      return;
    }
  }
  for (int u = 0; u < W; ++u) pixel(u, rays + static_cast<std::size_t>(u) * nss);
}

void Renderer::renderRows(const SE3d& T_w_b, TimeNs t_ns, int row0, int row1, cv::Mat& out,
                          const GroundRaster* raster) const {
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
  sampler.setPacketMarch(options_.packet_march);
  sampler.setPacketLanes(options_.packet_lanes);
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
    Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
    double albedo;
    if (hit.what == RayHit::What::kGround) {
      n = hit.n_w;
      albedo = groundAlbedo(sampler, p, n, d, hit.range, pixel_angle);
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
  const int group = std::max(1, kRayGroup / nss);
  std::vector<Eigen::Vector3d> dirs(static_cast<std::size_t>(group * nss));
  std::vector<double> angles(dirs.size());
  std::vector<RayHit> hits(dirs.size());
  std::vector<std::size_t> samples(dirs.size());
  std::vector<int> first(static_cast<std::size_t>(group + 1));
  // The columns of a flat row that renderFlatRowLanes leaves to the one-by-one code.
  std::vector<int> flat_left(flat ? static_cast<std::size_t>(W) : 0);

  for (int v = row0; v < row1; ++v) {
    float* dst = out.ptr<float>(v);
    if (flat) {
      if (casters.empty()) {
        renderFlatRow(R, o, v, sampler, [flat_irradiance](double, double) { return flat_irradiance; },
                      flat_irradiance, flat_left.data(), dst);
      } else {
        renderFlatRow(R, o, v, sampler, [&](double x, double y) {
          return sc.light.ambient + sun_irradiance * sunVisibility({x, y, h0});
        }, -1.0, flat_left.data(), dst);
      }
      continue;
    }
    if (sc.boxes.empty()) {
      if (casters.empty())
        renderGroundRow(R, o, v, sampler, raster, [](const Eigen::Vector3d&) { return 1.0; }, true, dst);
      else
        renderGroundRow(R, o, v, sampler, raster, sunVisibility, false, dst);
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
          samples[static_cast<std::size_t>(n)] = pix * static_cast<std::size_t>(nss) + static_cast<std::size_t>(k);
          ++n;
        }
      }
      first[static_cast<std::size_t>(u1 - u0)] = n;
      castRays(o, dirs.data(), angles.data(), n, t_ns, sampler, hits.data(), raster, samples.data());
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
  // Over a height field, the cell each sub-sample sees (kept per thread: its buffers are
  // reused from frame to frame).
  const GroundRaster* raster = nullptr;
  if (options_.raster_ground && !scene_->ground->isFlat()) {
    thread_local GroundRaster ground_raster;
    ground_raster.setOptions(options_.raster);
    const SE3d T_w_s = T_w_b * T_BS_;
    ground_raster.build(*scene_->ground, camera_, T_w_s.rotation(), T_w_s.translation(), rays_s_.data(),
                        pixel_angle_.data(), options_.supersampling, scene_->max_range_m,
                        options_.relief_footprint_scale);
    if (ground_raster.drawn()) raster = &ground_raster;
  }
  if (threads <= 1) {
    renderRows(T_w_b, t_ns, 0, camera_.height, out, raster);
    return out;
  }
  std::vector<std::thread> pool;
  // Interleaved bands of rows balance the load (the horizon is cheap, the near ground not).
  const int band = 16;
  std::atomic<int> next{0};
  for (int i = 0; i < threads; ++i) {
    pool.emplace_back([&] {
      for (int b = next.fetch_add(1); b * band < camera_.height; b = next.fetch_add(1))
        renderRows(T_w_b, t_ns, b * band, std::min(camera_.height, (b + 1) * band), out, raster);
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
