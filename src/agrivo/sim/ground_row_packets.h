#pragma once
// A height-field row's rays set up and their hits' lights prepared four at a time, in the lanes
// of vector operations (AVX2; ground_row_packets.cpp): the renderer's renderGroundRow
// (renderer.cpp) where every sub-sample has a ray and no shadow caster is in the scene, with the
// same operations in the same order (those of Eigen's products as it evaluates them), so the
// same values to the bit. Internal to the simulator.

#include <Eigen/Core>

#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

/// What a row's rays and lights need.
struct GroundRowLanes {
  double r[9] = {};            ///< the camera's rotation into the world, row-major
  double o[3] = {};            ///< the camera's centre in the world (m)
  double max_range = 0.0;      ///< the farthest hit (m)
  double ambient = 0.0;        ///< irradiance of a surface facing away from the sun
  double sun = 0.0;            ///< the sun's irradiance on a surface facing it
  double to_sun[3] = {0, 0, 1};  ///< unit vector towards the sun (world)
};

/// The world directions of the camera-frame rays r[i] (dirs[i] = R r[i]), each ray's march
/// footprint angle (angle[i] / sqrt(max(-d.z, 1e-3))) and range end t1[i] (max_range for a ray
/// that descends, -1 otherwise), for i < n. False (nothing done) where the CPU has no AVX2.
/// Eight rays at a time where lanes is 8 and the CPU has AVX-512, four otherwise: the same values.
bool setUpRaysLanes(const GroundRowLanes& row, const Eigen::Vector3f* r, const double* angle, int n,
                    Eigen::Vector3d* dirs, double* footprint_angle, double* t1, int lanes = 8);

/// For the rays i < n along dirs[i] that met the ground (g[i].t in (0, max_range)): hit[i], their
/// index m among those, the irradiance irr[i] of the surface there, and its point (px[m],
/// py[m]) and mip levels lods[m] for the albedo (the footprint angle[i] t / sqrt(cos i));
/// hit[i] = -1 for the others. Returns the number of hits, or -1 (nothing done) where the CPU
/// has no AVX2. Eight rays at a time where the CPU has AVX-512 and the sampler's packets take
/// eight lanes (Terrain::Sampler::setPacketLanes), four otherwise: the same values.
int shadeHitsLanes(const GroundRowLanes& row, const Terrain::Sampler::SurfaceHit* g, const Eigen::Vector3d* dirs,
                   const double* angle, int n, const Terrain::Sampler& sampler, int* hit, double* irr, double* px,
                   double* py, Terrain::Sampler::Lod* lods);

/// setUpRaysLanes' rays i < n - n % 8, eight at a time (ground_row_packets8.cpp; call only where
/// Terrain::Sampler::eightLanesAvailable()): the same values; returns how many rays it did.
int setUpRaysLanes8(const GroundRowLanes& row, const Eigen::Vector3f* r, const double* angle, int n,
                    Eigen::Vector3d* dirs, double* footprint_angle, double* t1);

/// shadeHitsLanes' rays i < n - n % 8, eight at a time (ground_row_packets8.cpp; call only where
/// Terrain::Sampler::eightLanesAvailable()), with the sampler's lodInvTexel(), lodMaxLevel() and
/// lodLevels(): the same values; returns how many rays it did, and *hits_out how many of them
/// met the ground.
int shadeHitsLanes8(const GroundRowLanes& row, const Terrain::Sampler::SurfaceHit* g, const Eigen::Vector3d* dirs,
                    const double* angle, int n, double inv_texel0, double max_level, int levels, int* hit,
                    double* irr, double* px, double* py, Terrain::Sampler::Lod* lods, int* hits_out);

}  // namespace agrivo::sim
