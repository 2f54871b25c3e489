#pragma once
// An image row over flat ground with 2x2 super-sampling, a pixel's four sub-samples in the
// lanes of vector operations (AVX2; flat_row_packets.cpp): the renderer's flat row (renderer.cpp,
// renderFlatRow) for the pixels whose four rays all meet the plane within range, with the same
// operations in the same order, so the same values to the bit. Internal to the simulator.

#include <Eigen/Core>
#include <cstddef>

#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

/// What one row needs: the camera-frame rays of its sub-samples (four a pixel, in the pixel's
/// order), each pixel's sub-sample angle, and the pose and light as renderFlatRow takes them.
struct FlatRowLanes {
  const Eigen::Vector3f* rays = nullptr;  ///< 4 * width rays
  const float* angles = nullptr;          ///< width sub-sample angles (rad)
  int width = 0;
  double r[9] = {};                       ///< the camera's rotation into the world, row-major
  double ox = 0.0, oy = 0.0;              ///< the camera's centre in the world (x, y)
  double dz0 = 0.0;                       ///< the plane's height less the centre's (m)
  double max_range = 0.0;                 ///< the farthest hit (m)
  double irradiance = 0.0;                ///< of the plane, the same everywhere
  double inv_n = 0.25;                    ///< 1 / sub-samples a pixel
};

/// Renders into dst[u] every pixel of the row whose four rays meet the plane within range, and
/// writes the others' columns to left[] (for the one-by-one code): returns how many those are.
/// Where the CPU has no AVX2 (Terrain::Sampler::packetMarchAvailable), renders none and returns
/// -1.
int renderFlatRowLanes(const FlatRowLanes& row, Terrain::Sampler& sampler, float* dst, int* left);

}  // namespace agrivo::sim
