// The lane ray march of Terrain::Sampler::firstHits (see terrain.h) in four lanes: the
// sub-samples of one pixel, nearly parallel rays, cross nearly the same blocks and cells of the
// same level and tile, so their set-up, their steps and their quadratics are computed in the
// lanes of one vector operation each (4-vectors of doubles: AVX2, on x86-64 CPUs that have
// it). The march itself is written once for any lane count (terrain_packets_lanes.h);
// terrain_packets8.cpp runs it in eight lanes where the CPU has AVX-512.
//
// Each lane does the one-by-one march's operations in the same order, on the same values: the
// same level, tile, descent to the tile's maximum, walk over the 8x8 blocks the ray passes
// above, cells crossed and roots, so the same hits to the bit. Where the march would look for
// its place again (locate), the lane is handed to it, at the parameter the march goes on from:
//  - a ray that would enter another tile, or take a coarser level where it enters a block (as
//    the march does: levelFor at the block's entry), at that entry plus the march's nudge;
//  - a ray that passes above its first tile, where it leaves it (plus the nudge);
//  - a ray that starts at another level or in another tile than the packet's first, from its
//    start.
// The lanes of a packet take their steps together until the last of them is done.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

#if defined(__x86_64__)

bool Terrain::Sampler::packetMarchAvailable() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
}

// Everything below is compiled for AVX2 (4-vectors of doubles in one register) and called only
// where the CPU has it (packetMarchAvailable). Its helpers take and return such vectors; they
// are internal to this file, so the ABI GCC warns about (AVX vectors without AVX) is not used.
// No templates of the standard library are instantiated here: an out-of-line copy compiled for
// AVX2 could be the one the linker keeps for the whole program.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2")

}  // namespace agrivo::sim

#include "agrivo/sim/packet_math.h"

namespace agrivo::sim {
}  // namespace agrivo::sim

#include "agrivo/sim/terrain_packets_lanes.h"

namespace agrivo::sim {

int Terrain::Sampler::marchPackets(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count,
                                   const double* t0s, const double* t1s, const double* pixel_angles,
                                   SurfaceHit* hits, int* left, double* left_t0) {
  return marchLanes<4>(o, dirs, count, t0s, t1s, pixel_angles, hits, left, left_t0);
}

#pragma GCC pop_options

#else  // not x86-64: the one-by-one march only

bool Terrain::Sampler::packetMarchAvailable() { return false; }

int Terrain::Sampler::marchPackets(const Eigen::Vector3d&, const Eigen::Vector3d*, int count, const double* t0s,
                                   const double*, const double*, SurfaceHit* hits, int* left, double* left_t0) {
  for (int k = 0; k < count; ++k) {
    hits[k] = SurfaceHit();
    left[k] = k;
    left_t0[k] = t0s[k];
  }
  return count;
}

#endif

}  // namespace agrivo::sim
