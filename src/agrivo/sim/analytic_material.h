#pragma once
// Materials with closed-form, exactly band-limited values, for known-answer tests and
// benchmarks: a sum of plane waves (the box average of sin over a texel is the point value
// times sinc factors), optionally over a smooth, sinusoidal relief.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "agrivo/sim/material.h"

namespace agrivo::sim {

struct PlaneWave {
  Eigen::Vector2d k{0.0, 0.0};  ///< wave vector (rad/m)
  double amplitude = 0.0;       ///< albedo (or height, m) amplitude
  double phase = 0.0;           ///< rad
};

struct AnalyticMaterialParams {
  double mean_albedo = 0.45;             ///< albedo offset
  std::vector<PlaneWave> albedo_waves;   ///< albedo = mean + sum a sin(k.x + phase), clamped to [0, 1]
  std::vector<PlaneWave> height_waves;   ///< height = sum a sin(k.x + phase) (m)
  double texel_m = 0.5e-3;               ///< finest texel worth asking (m)
  /// A random, isotropic set of `count` albedo waves with wavelengths in
  /// [min_wavelength_m, max_wavelength_m] and total amplitude `contrast`, deterministic in seed.
  static AnalyticMaterialParams randomTexture(std::uint64_t seed, int count = 24,
                                              double min_wavelength_m = 0.004,
                                              double max_wavelength_m = 0.08, double contrast = 0.35);
};

class AnalyticMaterial final : public Material {
 public:
  explicit AnalyticMaterial(AnalyticMaterialParams params);
  std::string name() const override { return "analytic"; }
  void fillTile(const TileRequest& req, float* albedo, float* height) const override;
  double finestTexel() const override { return params_.texel_m; }
  double minHeight() const override { return -height_bound_; }
  double maxHeight() const override { return height_bound_; }
  /// Point values (no filtering), for tests.
  double albedoAt(double x, double y) const;
  double heightAt(double x, double y) const;

 private:
  AnalyticMaterialParams params_;
  double height_bound_ = 0.0;
};

}  // namespace agrivo::sim
