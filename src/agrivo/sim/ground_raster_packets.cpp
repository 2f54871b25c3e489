// GroundRaster's vector lanes on x86-64 CPUs with AVX2. hits() four rays at a time: the rays
// whose cell the raster found are taken in groups of four, and hitOne's operations are done in
// the lanes of 4-vectors of doubles (hitLanes<4>, ground_raster_hits_lanes.h; eight lanes where
// the CPU has AVX-512, ground_raster_cells16.cpp). And build()'s cells
// set up eight at a time (setUpCells): their corners' projections read as 8-vectors of floats,
// and the set-up's float operations done in their lanes (its diagonal's test in doubles), as
// build() does them one by one.

#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/ground_raster.h"
#include "agrivo/sim/raster_cells.h"

namespace agrivo::sim {

#if defined(__x86_64__)

// Everything below is compiled for AVX2 and called only where the CPU has it (hits() asks
// Terrain::Sampler::packetMarchAvailable); the vectors stay inside this file.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2")

}  // namespace agrivo::sim

#include "agrivo/sim/packet_math.h"

#include "agrivo/sim/ground_raster_hits_lanes.h"

namespace agrivo::sim {

int GroundRaster::hitPackets(const std::size_t* samples, const Eigen::Vector3d* dirs,
                             const double* footprint_angles, const double* t_ends, int count,
                             Terrain::Sampler::SurfaceHit* out, int* left) const {
  return hitLanes<4>(samples, dirs, footprint_angles, t_ends, count, out, left);
}

namespace {
typedef float F8 __attribute__((vector_size(32)));
typedef std::int32_t J8 __attribute__((vector_size(32)));
// Lane k's sign bit at bit k (for raster_cells_lanes.h).
inline int laneBits(J8 m) { return __builtin_ia32_movmskps256((F8)m); }
}  // namespace

}  // namespace agrivo::sim

#include "agrivo/sim/raster_cells_lanes.h"

namespace agrivo::sim {

unsigned GroundRaster::setUpCells(const Grid& g, int ai, int aj, int W2,
                                  CellSetup* out) const {
  const auto nj = static_cast<std::size_t>(g.nj);
  const std::size_t q00 = g.base + static_cast<std::size_t>(ai) * nj + static_cast<std::size_t>(aj);
  // The diagonal of cells aj .. aj + 7, as build() tests it (in doubles).
  J8 along_ac = {-1, -1, -1, -1, -1, -1, -1, -1};
  if (options_.conservative_diagonal) {
    const F8 h00 = loadLanes<F8>(heights_.data() + q00), h10 = loadLanes<F8>(heights_.data() + q00 + nj);
    const F8 h01 = loadLanes<F8>(heights_.data() + q00 + 1), h11 = loadLanes<F8>(heights_.data() + q00 + nj + 1);
    for (int half = 0; half < 2; ++half) {
      const F4 a = {h00[4 * half], h00[4 * half + 1], h00[4 * half + 2], h00[4 * half + 3]};
      const F4 b = {h10[4 * half], h10[4 * half + 1], h10[4 * half + 2], h10[4 * half + 3]};
      const F4 c = {h01[4 * half], h01[4 * half + 1], h01[4 * half + 2], h01[4 * half + 3]};
      const F4 d = {h11[4 * half], h11[4 * half + 1], h11[4 * half + 2], h11[4 * half + 3]};
      const I4 ge = (__builtin_convertvector(a, D4) - __builtin_convertvector(b, D4)) -
                        (__builtin_convertvector(c, D4) - __builtin_convertvector(d, D4)) >=
                    splat(0.0);
      for (int l = 0; l < 4; ++l) along_ac[4 * half + l] = ge[l] ? -1 : 0;
    }
  }
  CellLanes<F8, J8> c;
  if (!setUpCellLanes(pu_.data(), pv_.data(), pw_.data(), q00, nj, along_ac, W2, g.y_first, g.y_end,
                      options_.cull_back_faces, &c))
    return 0;
  const int drawn = laneBits(c.draw);
  for (int l = 0; l < 8; ++l)
    if (drawn >> l & 1) out[l] = cellOfLane(c, l, static_cast<std::int32_t>((ai << 16) | (aj + l)));
  return static_cast<unsigned>(drawn);
}

#pragma GCC pop_options

#else  // not x86-64: one by one (setUpCells is not called)

unsigned GroundRaster::setUpCells(const Grid&, int, int, int, CellSetup*) const { return 0; }

int GroundRaster::hitPackets(const std::size_t* samples, const Eigen::Vector3d* dirs,
                             const double* footprint_angles, const double* t_ends, int count,
                             Terrain::Sampler::SurfaceHit* out, int* left) const {
  return hitEach(samples, dirs, footprint_angles, t_ends, count, out, left);
}

#endif

}  // namespace agrivo::sim
