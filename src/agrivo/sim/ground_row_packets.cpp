// setUpRaysLanes and shadeHitsLanes (ground_row_packets.h): four rays at a time in the lanes of
// 4-vectors of doubles (AVX2). Each lane does renderGroundRow's operations (renderer.cpp) in
// their order. Eigen evaluates a 3x3 matrix times a vector as (R(i,0) x + R(i,1) y) + R(i,2) z
// for the first two rows (a packet of two) and R(2,0) x + (R(2,1) y + R(2,2) z) for the third
// (its unrolled sum splits three terms into one and two), and a dot product of 3-vectors as
// (a.x b.x + a.y b.y) + a.z b.z; so do these lanes. The rays left over (n % 4) are done one at a
// time with the same formulas.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/ground_row_packets.h"

namespace agrivo::sim {

#if defined(__x86_64__)

// Compiled for AVX2 and called only where the CPU has it; the vectors stay inside this file,
// so the ABI GCC warns about (AVX vectors without AVX) is not used. Of the sampler it calls
// lodFor (inlined, also at -O1 under the sanitizers), and of Eigen nothing: the vectors'
// memory is read and written directly.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2")

}  // namespace agrivo::sim

#include "agrivo/sim/packet_math.h"

namespace agrivo::sim {
namespace {

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "a Vector3f is its three floats");
static_assert(sizeof(Terrain::Sampler::SurfaceHit) == 3 * sizeof(double), "a SurfaceHit is its three doubles");

}  // namespace

bool setUpRaysLanes(const GroundRowLanes& row, const Eigen::Vector3f* r, const double* angle, int n,
                    Eigen::Vector3d* dirs, double* footprint_angle, double* t1, int lanes) {
  if (!Terrain::Sampler::packetMarchAvailable()) return false;
  const double* m = row.r;
  const D4 r00 = splat(m[0]), r01 = splat(m[1]), r02 = splat(m[2]), r10 = splat(m[3]), r11 = splat(m[4]),
           r12 = splat(m[5]), r20 = splat(m[6]), r21 = splat(m[7]), r22 = splat(m[8]);
  const D4 floor_dz = splat(1e-3), descends = splat(-1e-12), max_range = splat(row.max_range), none = splat(-1.0);
  // (The vectors' memory directly: no Eigen function is compiled here, see above.)
  const float* rays = reinterpret_cast<const float*>(r);
  double* out = reinterpret_cast<double*>(dirs);
  int i = 0;
  if (lanes == 8 && Terrain::Sampler::eightLanesAvailable())
    i = setUpRaysLanes8(row, r, angle, n, dirs, footprint_angle, t1);
  for (; i + 4 <= n; i += 4) {
    D4 rx, ry, rz;
    loadTriples(rays + 3 * i, &rx, &ry, &rz);
    const D4 dx = (r00 * rx + r01 * ry) + r02 * rz;
    const D4 dy = (r10 * rx + r11 * ry) + r12 * rz;
    const D4 dz = r20 * rx + (r21 * ry + r22 * rz);
    storeTriples(out + 3 * i, dx, dy, dz);
    D4 ang;
    std::memcpy(&ang, angle + i, sizeof ang);
    const D4 down = -dz;
    // std::max(-d.z, 1e-3); vsqrtpd rounds as std::sqrt does.
    const D4 fa = ang / __builtin_ia32_sqrtpd256(down < floor_dz ? floor_dz : down);
    const D4 te = dz < descends ? max_range : none;
    std::memcpy(footprint_angle + i, &fa, sizeof fa);
    std::memcpy(t1 + i, &te, sizeof te);
  }
  for (; i < n; ++i) {
    const double rx = rays[3 * i], ry = rays[3 * i + 1], rz = rays[3 * i + 2];
    const double dz = m[6] * rx + (m[7] * ry + m[8] * rz);
    out[3 * i] = (m[0] * rx + m[1] * ry) + m[2] * rz;
    out[3 * i + 1] = (m[3] * rx + m[4] * ry) + m[5] * rz;
    out[3 * i + 2] = dz;
    footprint_angle[i] = angle[i] / std::sqrt(-dz < 1e-3 ? 1e-3 : -dz);
    t1[i] = dz < -1e-12 ? row.max_range : -1.0;
  }
  return true;
}

int shadeHitsLanes(const GroundRowLanes& row, const Terrain::Sampler::SurfaceHit* g, const Eigen::Vector3d* dirs,
                   const double* angle, int n, const Terrain::Sampler& sampler, int* hit, double* irr, double* px,
                   double* py, Terrain::Sampler::Lod* lods) {
  if (!Terrain::Sampler::packetMarchAvailable()) return -1;
  const D4 zero = splat(0.0), one = splat(1.0), max_range = splat(row.max_range), floor_cos = splat(1e-3);
  const D4 ox = splat(row.o[0]), oy = splat(row.o[1]);
  const D4 sx = splat(row.to_sun[0]), sy = splat(row.to_sun[1]), sz = splat(row.to_sun[2]);
  const D4 ambient = splat(row.ambient), sun = splat(row.sun);
  const D4 inv_texel0 = splat(sampler.lodInvTexel());
  const double max_level = sampler.lodMaxLevel();
  const int levels = sampler.lodLevels();
  auto splatF = [](float v) { return F4{v, v, v, v}; };
  auto splatJ = [](std::int32_t v) { return J4{v, v, v, v}; };
  const double* d3 = reinterpret_cast<const double*>(dirs);
  int m = 0;
  int i = 0;
  if (sampler.packetLanes() == 8 && Terrain::Sampler::eightLanesAvailable())
    i = shadeHitsLanes8(row, g, dirs, angle, n, sampler.lodInvTexel(), max_level, levels, hit, irr, px, py, lods, &m);
  for (; i + 4 <= n; i += 4) {
    D4 t, gx, gy, dx, dy, dz;
    loadTriples(&g[i].t, &t, &gx, &gy);
    loadTriples(d3 + 3 * i, &dx, &dy, &dz);
    const int met = movemask((t > zero) & (t < max_range));
    if (met == 0) {
      for (int k = 0; k < 4; ++k) hit[i + k] = -1;
      continue;
    }
    // unitNormal (renderer.cpp): one square root and one division.
    const D4 inv_len = one / __builtin_ia32_sqrtpd256((gx * gx + gy * gy) + one);
    const D4 nx = -gx * inv_len, ny = -gy * inv_len, nz = inv_len;
    const D4 lit = ambient + sun * vmax(zero, (nx * sx + ny * sy) + nz * sz);
    const D4 cos_d = vabs((nx * dx + ny * dy) + nz * dz);
    const D4 footprint = (t * D4{angle[i], angle[i + 1], angle[i + 2], angle[i + 3]}) /
                         __builtin_ia32_sqrtpd256(cos_d < floor_cos ? floor_cos : cos_d);
    const D4 qx = ox + t * dx, qy = oy + t * dy;
    // lodFor lane by lane: levelFor, its level (the truncation), blend (rounded to float) and
    // whether the next level is blended in, the same operations.
    const D4 l = levelsFor(footprint * inv_texel0, max_level);
    const J4 level = __builtin_convertvector(l, J4);
    const F4 blend = __builtin_convertvector(l - __builtin_convertvector(level, D4), F4);
    const J4 two = ~((blend < splatF(1e-3f)) | (level + 1 >= splatJ(levels)));
    storeShaded<4>(met, lit, level, blend, two, qx, qy, hit + i, irr + i, lods, px, py, &m);
  }
  for (; i < n; ++i) {
    const double t = g[i].t;
    if (!(t > 0.0 && t < row.max_range)) {
      hit[i] = -1;
      continue;
    }
    const double inv_len = 1.0 / std::sqrt((g[i].dzdx * g[i].dzdx + g[i].dzdy * g[i].dzdy) + 1.0);
    const double nx = -g[i].dzdx * inv_len, ny = -g[i].dzdy * inv_len, nz = inv_len;
    const double s = (nx * row.to_sun[0] + ny * row.to_sun[1]) + nz * row.to_sun[2];
    irr[i] = row.ambient + row.sun * (0.0 < s ? s : 0.0);
    const double* d = d3 + 3 * i;
    const double c = std::fabs((nx * d[0] + ny * d[1]) + nz * d[2]);
    lods[m] = sampler.lodFor(t * angle[i] / std::sqrt(c < 1e-3 ? 1e-3 : c));
    px[m] = row.o[0] + t * d[0];
    py[m] = row.o[1] + t * d[1];
    hit[i] = m++;
  }
  return m;
}

#pragma GCC pop_options

#else  // not x86-64: renderGroundRow does it one by one

bool setUpRaysLanes(const GroundRowLanes&, const Eigen::Vector3f*, const double*, int, Eigen::Vector3d*, double*,
                    double*, int) {
  return false;
}
int shadeHitsLanes(const GroundRowLanes&, const Terrain::Sampler::SurfaceHit*, const Eigen::Vector3d*, const double*,
                   int, const Terrain::Sampler&, int*, double*, double*, double*, Terrain::Sampler::Lod*) {
  return -1;
}

#endif

}  // namespace agrivo::sim
