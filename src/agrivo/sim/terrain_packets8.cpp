// The lane march of Terrain::Sampler::firstHits in eight lanes (marchPackets8): the same march
// as terrain_packets.cpp's four lanes (one source, terrain_packets_lanes.h), in 8-vectors of
// doubles, one AVX-512 register each, on x86-64 CPUs that have AVX-512F, DQ and VL. Eight
// consecutive rays of a sub-sample row (the sub-samples of four pixels) march together; each
// lane does the one-by-one march's operations in the same order, so the same hits to the bit.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

#if defined(__x86_64__)

bool Terrain::Sampler::eightLanesAvailable() {
  static const bool avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                             __builtin_cpu_supports("avx512vl") && packetMarchAvailable();
  return avx512;
}

// Everything below is compiled for AVX-512 and called only where the CPU has it
// (eightLanesAvailable); as in terrain_packets.cpp, the vectors stay inside this file and no
// template of the standard library is instantiated here. AVX-512F has fused multiply-adds,
// which GCC would contract a * b + c into (its default for C++, -ffp-contract=fast): the one-
// by-one march and the four lanes round each product, so contraction is off here, to keep
// the same operations and the same hits to the bit.
#pragma GCC diagnostic ignored "-Wpsabi"
#pragma GCC push_options
#pragma GCC target("avx2,avx512f,avx512dq,avx512vl")
#pragma GCC optimize("fp-contract=off")

}  // namespace agrivo::sim

#include <immintrin.h>

#include "agrivo/sim/packet_math.h"
#include "agrivo/sim/packet_math8.h"
#include "agrivo/sim/terrain_packets_lanes.h"

namespace agrivo::sim {

int Terrain::Sampler::marchPackets8(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count,
                                    const double* t0s, const double* t1s, const double* pixel_angles,
                                    SurfaceHit* hits, int* left, double* left_t0) {
  return marchLanes<8>(o, dirs, count, t0s, t1s, pixel_angles, hits, left, left_t0);
}

#pragma GCC pop_options

#else  // not x86-64: no eight-lane march

bool Terrain::Sampler::eightLanesAvailable() { return false; }

int Terrain::Sampler::marchPackets8(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, int count,
                                    const double* t0s, const double* t1s, const double* pixel_angles,
                                    SurfaceHit* hits, int* left, double* left_t0) {
  return marchPackets(o, dirs, count, t0s, t1s, pixel_angles, hits, left, left_t0);
}

#endif

}  // namespace agrivo::sim
