#include "agrivo/sim/sensor.h"

#include <cmath>
#include <vector>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"

namespace agrivo::sim {

bool SensorOptions::Check(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (!(exposure > 0.0) || !std::isfinite(exposure)) return fail("exposure must be > 0");
  if (!(vignetting >= 0.0 && vignetting < 1.0)) return fail("vignetting must be in [0, 1)");
  if (!(full_well_e > 0.0)) return fail("full_well_e must be > 0");
  if (!(read_noise_e >= 0.0)) return fail("read_noise_e must be >= 0");
  if (!(gamma > 0.0)) return fail("gamma must be > 0");
  return true;
}

cv::Mat applySensor(const cv::Mat& radiance, const SensorOptions& o, double exposure_scale, std::uint64_t seed) {
  AGRIVO_CHECK(radiance.type() == CV_32FC1, "radiance must be CV_32FC1");
  std::string why;
  if (!o.Check(&why)) throw InvalidArgument("SensorOptions: " + why);
  const int W = radiance.cols, H = radiance.rows;
  cv::Mat noise;
  if (o.noise) {
    noise.create(H, W, CV_32FC1);
    cv::RNG rng(seed ? seed : 0x9E3779B97F4A7C15ull);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  }
  // Lookup table for the gamma: signal in [0, 1] sampled at 4096 steps.
  std::vector<std::uint8_t> lut(4097);
  for (int i = 0; i <= 4096; ++i)
    lut[static_cast<std::size_t>(i)] =
        cv::saturate_cast<std::uint8_t>(255.0 * std::pow(i / 4096.0, 1.0 / o.gamma));
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  const double r2_corner = cx * cx + cy * cy;
  const double gain = o.exposure * exposure_scale;
  cv::Mat out(H, W, CV_8UC1);
  for (int v = 0; v < H; ++v) {
    const float* src = radiance.ptr<float>(v);
    const float* nz = o.noise ? noise.ptr<float>(v) : nullptr;
    std::uint8_t* dst = out.ptr<std::uint8_t>(v);
    const double dy2 = (v - cy) * (v - cy);
    for (int u = 0; u < W; ++u) {
      const double r2 = ((u - cx) * (u - cx) + dy2) / r2_corner;
      double s = std::max(0.0, static_cast<double>(src[u])) * gain * (1.0 - o.vignetting * r2);
      if (nz) {
        const double e = std::min(s, 2.0) * o.full_well_e;
        s += static_cast<double>(nz[u]) * std::sqrt(e + o.read_noise_e * o.read_noise_e) / o.full_well_e;
      }
      const double c = std::clamp(s, 0.0, 1.0);
      dst[u] = lut[static_cast<std::size_t>(std::lround(c * 4096.0))];
    }
  }
  return out;
}

}  // namespace agrivo::sim
