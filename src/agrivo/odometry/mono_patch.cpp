#include "agrivo/odometry/mono_patch.h"

#include <Eigen/LU>
#include <cmath>

namespace agrivo::mono {

bool makeTemplate(const ImageViewU8& img, int u, int v, int half, PatchTemplate* t) {
  if (u - half - 1 < 0 || v - half - 1 < 0 || u + half + 1 >= img.width ||
      v + half + 1 >= img.height)
    return false;
  const int side = 2 * half + 1;
  const std::size_t n = static_cast<std::size_t>(side * side);
  t->half = half;
  t->value.resize(n);
  t->gx.resize(n);
  t->gy.resize(n);
  double mean = 0.0;
  std::size_t k = 0;
  for (int j = -half; j <= half; ++j) {
    const std::uint8_t* r = img.row(v + j);
    const std::uint8_t* ru = img.row(v + j - 1);
    const std::uint8_t* rd = img.row(v + j + 1);
    for (int i = -half; i <= half; ++i, ++k) {
      const int x = u + i;
      t->value[k] = r[x];
      t->gx[k] = 0.5f * (static_cast<float>(r[x + 1]) - static_cast<float>(r[x - 1]));
      t->gy[k] = 0.5f * (static_cast<float>(rd[x]) - static_cast<float>(ru[x]));
      mean += r[x];
    }
  }
  mean /= static_cast<double>(n);
  double var = 0.0;
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  for (k = 0; k < n; ++k) {
    t->value[k] -= static_cast<float>(mean);
    var += static_cast<double>(t->value[k] * t->value[k]);
    const double gx = t->gx[k], gy = t->gy[k];
    H(0, 0) += gx * gx;
    H(0, 1) += gx * gy;
    H(1, 1) += gy * gy;
  }
  H(1, 0) = H(0, 1);
  t->spread = std::sqrt(var / static_cast<double>(n));
  const double det = H.determinant();
  if (!(det > 1e-6 * H.trace() * H.trace()) || t->spread < 0.5) return false;
  t->H = H;
  t->H_inv = H.inverse();
  return true;
}

std::optional<double> trackPatch(const ImageViewU8& img, const PatchTemplate& t,
                                 const Eigen::Matrix2d& A, Eigen::Vector2d* c, int max_iterations,
                                 double epsilon_px) {
  const int h = t.half;
  const int side = 2 * h + 1;
  const std::size_t n = static_cast<std::size_t>(side * side);
  thread_local std::vector<float> sample;
  sample.resize(n);
  const Eigen::Vector2d start = *c;
  const double reach = h * (std::abs(A(0, 0)) + std::abs(A(0, 1)) + std::abs(A(1, 0)) + std::abs(A(1, 1)));
  double rms = 0.0;
  for (int it = 0; it < max_iterations; ++it) {
    const double cx = c->x(), cy = c->y();
    if (cx - reach < 0.0 || cy - reach < 0.0 || cx + reach >= img.width - 1.0 ||
        cy + reach >= img.height - 1.0)
      return std::nullopt;
    // Sample I(c + A o) bilinearly.
    double sum = 0.0, sum2 = 0.0;
    std::size_t k = 0;
    for (int j = -h; j <= h; ++j) {
      double x = cx + A(0, 0) * (-h) + A(0, 1) * j;
      double y = cy + A(1, 0) * (-h) + A(1, 1) * j;
      for (int i = -h; i <= h; ++i, ++k, x += A(0, 0), y += A(1, 0)) {
        const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
        const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
        const std::uint8_t* r0 = img.row(y0) + x0;
        const std::uint8_t* r1 = img.row(y0 + 1) + x0;
        const float top = static_cast<float>(r0[0]) + fx * (static_cast<float>(r0[1]) - static_cast<float>(r0[0]));
        const float bot = static_cast<float>(r1[0]) + fx * (static_cast<float>(r1[1]) - static_cast<float>(r1[0]));
        const float s = top + fy * (bot - top);
        sample[k] = s;
        sum += static_cast<double>(s);
        sum2 += static_cast<double>(s * s);
      }
    }
    const double mean = sum / static_cast<double>(n);
    const double var = sum2 / static_cast<double>(n) - mean * mean;
    if (!(var > 0.25)) return std::nullopt;
    const float gain = static_cast<float>(t.spread / std::sqrt(var));
    const float m = static_cast<float>(mean);
    double bx = 0.0, by = 0.0, sse = 0.0;
    for (k = 0; k < n; ++k) {
      const float e = (sample[k] - m) * gain - t.value[k];
      bx += static_cast<double>(t.gx[k] * e);
      by += static_cast<double>(t.gy[k] * e);
      sse += static_cast<double>(e * e);
    }
    rms = std::sqrt(sse / static_cast<double>(n));
    const Eigen::Vector2d delta = t.H_inv * Eigen::Vector2d(bx, by);
    const Eigen::Vector2d step = A * delta;
    *c -= step;
    if ((*c - start).norm() > side) return std::nullopt;
    if (step.norm() < epsilon_px) break;
  }
  return rms;
}

}  // namespace agrivo::mono
