#pragma once
// Hash-based, band-limited noise for the ground materials (no tables: lattice values come
// from a 64-bit integer hash of (seed, octave, ix, iy), so nothing repeats within the range
// of int64 lattice indices, far beyond 100 m).
//
// Value noise of one octave with lattice spacing (lx, ly):
//   f(x, y) = sum_ij v_ij K(x / lx - i) K(y / ly - j),  K(u) = 1 - 3u^2 + 2|u|^3 (|u| < 1),
// v_ij uniform in [-1, 1]. K is separable and has a closed-form integral, so the box average
// of f over a texel [x0, x1] x [y0, y1] is exactly sum_ij v_ij Wx_i Wy_j with
// Wx_i = (G(x1 / lx - i) - G(x0 / lx - i)) / ((x1 - x0) / lx), G = integral of K.
// fBm sums octaves; octaves whose spacing is below kFbmDropRatio * texel are dropped (their
// exact box average has std about spacing / texel of their amplitude, i.e. < 1/4).

#include <cstdint>
#include <vector>

#include "agrivo/core/hash.h"
#include "agrivo/sim/material.h"

namespace agrivo::sim {

using agrivo::mix64;  // splitmix64 step (agrivo/core/hash.h)

/// Hash of a seed and two signed lattice indices.
inline std::uint64_t hash2(std::uint64_t seed, std::int64_t a, std::int64_t b) {
  return mix64(seed ^ mix64(static_cast<std::uint64_t>(a) * 0xd6e8feb86659fd93ULL ^
                            mix64(static_cast<std::uint64_t>(b) + 0x632be59bd9b4e019ULL)));
}

/// Hash to a double uniform in [0, 1).
inline double hashToUnit(std::uint64_t h) {
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

/// A small deterministic generator (splitmix64 sequence) for per-cell random values.
class CellRng {
 public:
  explicit CellRng(std::uint64_t state) : state_(state) {}
  /// Uniform in [0, 1).
  double uniform() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return hashToUnit(mix64(state_));
  }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Integer uniform in [lo, hi] (inclusive).
  int uniformInt(int lo, int hi) {
    return lo + static_cast<int>(uniform() * static_cast<double>(hi - lo + 1));
  }

 private:
  std::uint64_t state_;
};

/// Margin added to the reported height bounds (m): covers float rounding of the outputs.
inline constexpr double kHeightBoundMargin = 1e-6;

/// Octaves finer than this fraction of the texel are dropped (see the file comment).
inline constexpr double kFbmDropRatio = 0.25;

/// Fractional Brownian motion (sum of value-noise octaves) parameters.
struct FbmParams {
  double wavelength_m = 0.05;  ///< lattice spacing of the first (coarsest) octave along x (m)
  int octaves = 4;             ///< number of octaves (-)
  double lacunarity = 2.03;    ///< spacing ratio between successive octaves (-), > 1
  double gain = 0.5;           ///< amplitude ratio between successive octaves (-)
  double amplitude = 1.0;      ///< amplitude of the first octave (output units)
  double aspect = 1.0;         ///< lattice spacing along y / along x (-); != 1: anisotropic

  /// Bound of |fbm| (output units): the sum of the octave amplitudes.
  double bound() const;
  /// Spacing of the finest octave along its shorter axis (m).
  double finestWavelength() const;
  /// True when the parameters are usable (positive spacing, lacunarity > 1, ...).
  bool valid() const;
};

/// One row of an octave's lattice values: out[a] = 2 hashToUnit(hash2(seed, a0 + a, b)) - 1,
/// rounded to float, for a in [0, count). Eight at a time where the CPU has AVX-512 (its 64-bit
/// multiplies), the same values to the bit; lanes = false: one by one.
void latticeRow(std::uint64_t seed, std::int64_t a0, std::int64_t b, int count, float* out, bool lanes = true);

/// Adds the texel-box average of the fBm to out[j * n + i] (n * n floats).
/// stream distinguishes independent noise fields drawn from the same seed. lanes: the lattice
/// values and the sums along y eight at a time where the CPU has AVX-512 (the same values to
/// the bit); false: one by one.
void addFbm(const TileRequest& req, const FbmParams& params, std::uint64_t seed,
            std::uint64_t stream, float* out, bool lanes = true);

/// Same, into a fresh array.
std::vector<float> fbmTile(const TileRequest& req, const FbmParams& params, std::uint64_t seed,
                           std::uint64_t stream);

}  // namespace agrivo::sim
