#pragma once
// Image sensor effects applied to a rendered radiance image: exposure, vignetting, shot and
// read noise, gamma, quantisation to 8 bits. Deterministic for a given seed.

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace agrivo::sim {

struct SensorOptions {
  double exposure = 1.0;       ///< gain from scene radiance to sensor signal (1 = full scale)
  double vignetting = 0.2;     ///< loss of irradiance at the image corner: 1 - v * (r / r_corner)^2
  bool noise = true;           ///< add shot and read noise
  double full_well_e = 6000.0; ///< electrons at full scale: shot noise sigma = sqrt(electrons)
  double read_noise_e = 6.0;   ///< read noise, electrons (std dev)
  double gamma = 2.2;          ///< output encoding value = signal^(1/gamma); 1 = linear
  bool Check(std::string* why) const;
};

/// 8-bit image (CV_8UC1) from a radiance image (CV_32FC1). exposure_scale multiplies
/// options.exposure (per-frame exposure changes); seed selects the noise.
cv::Mat applySensor(const cv::Mat& radiance, const SensorOptions& options, double exposure_scale,
                    std::uint64_t seed);

}  // namespace agrivo::sim
