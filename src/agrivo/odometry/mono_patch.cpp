#include "agrivo/odometry/mono_patch.h"
#include "agrivo/odometry/lanes.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace agrivo::mono {

bool makeTemplate(const ImageViewU8& img, int u, int v, int half, PatchTemplate* t) {
  if (u - half - 1 < 0 || v - half - 1 < 0 || u + half + 1 >= img.width ||
      v + half + 1 >= img.height)
    return false;
  const int side = 2 * half + 1;
  const int stride = (side + 3) / 4 * 4;
  const std::size_t n = static_cast<std::size_t>(side * side);
  const std::size_t padded = static_cast<std::size_t>(side * stride);
  t->half = half;
  t->stride = stride;
  t->value.assign(padded, 0.0f);
  t->gx.assign(padded, 0.0f);
  t->gy.assign(padded, 0.0f);
  t->mask.assign(padded, 0.0f);
  double mean = 0.0;
  for (int j = -half; j <= half; ++j) {
    const std::uint8_t* r = img.row(v + j);
    const std::uint8_t* ru = img.row(v + j - 1);
    const std::uint8_t* rd = img.row(v + j + 1);
    for (int i = -half; i <= half; ++i) {
      const std::size_t k = static_cast<std::size_t>((j + half) * stride + i + half);
      const int x = u + i;
      t->value[k] = r[x];
      t->gx[k] = 0.5f * (static_cast<float>(r[x + 1]) - static_cast<float>(r[x - 1]));
      t->gy[k] = 0.5f * (static_cast<float>(rd[x]) - static_cast<float>(ru[x]));
      t->mask[k] = 1.0f;
      mean += r[x];
    }
  }
  mean /= static_cast<double>(n);
  double var = 0.0;
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  t->sum_gx = t->sum_gy = t->sum_gx_t = t->sum_gy_t = 0.0;
  for (std::size_t k = 0; k < padded; ++k) {
    if (t->mask[k] == 0.0f) continue;
    t->value[k] -= static_cast<float>(mean);
    const double T = t->value[k], gx = t->gx[k], gy = t->gy[k];
    var += T * T;
    H(0, 0) += gx * gx;
    H(0, 1) += gx * gy;
    H(1, 1) += gy * gy;
    t->sum_gx += gx;
    t->sum_gy += gy;
    t->sum_gx_t += gx * T;
    t->sum_gy_t += gy * T;
  }
  H(1, 0) = H(0, 1);
  t->sum_t2 = var;
  t->spread = std::sqrt(var / static_cast<double>(n));
  const double det = H.determinant();
  if (!(det > 1e-6 * H.trace() * H.trace()) || t->spread < 0.5) return false;
  t->H = H;
  t->H_inv = H.inverse();
  return true;
}

using lanes::Lanes;
using lanes::LanesI;
using lanes::load;
using lanes::sum;

std::optional<double> trackPatch(const ImageViewU8& img, const PatchTemplate& t,
                                 const Eigen::Matrix2d& A, Eigen::Vector2d* c, int max_iterations,
                                 double epsilon_px) {
  const int h = t.half;
  const int side = 2 * h + 1;
  const double n = static_cast<double>(side * side);
  const Eigen::Vector2d start = *c;
  const double reach = h * (std::abs(A(0, 0)) + std::abs(A(0, 1)) + std::abs(A(1, 0)) + std::abs(A(1, 1)));
  // The padding lanes (offsets beyond h) must sample inside the image too: one more column.
  const double reach_pad = reach + (t.stride - side) * (std::abs(A(0, 0)) + std::abs(A(1, 0)));
  const auto stride_px = static_cast<std::int32_t>(img.stride_bytes);
  const float a00 = static_cast<float>(A(0, 0)), a10 = static_cast<float>(A(1, 0));
  const Lanes lane = {0.0f, 1.0f, 2.0f, 3.0f};
  double rms = 0.0;
  for (int it = 0; it < max_iterations; ++it) {
    const double cx = c->x(), cy = c->y();
    if (cx - reach_pad < 0.0 || cy - reach_pad < 0.0 || cx + reach_pad >= img.width - 1.0 ||
        cy + reach_pad >= img.height - 1.0)
      return std::nullopt;
    // One pass over I(c + A o), bilinear: sums of s, s^2, gx s, gy s and T s.
    Lanes ss = {}, ss2 = {}, sgx = {}, sgy = {}, sts = {};
    for (int j = -h; j <= h; ++j) {
      const float x_row = static_cast<float>(cx + A(0, 0) * (-h) + A(0, 1) * j);
      const float y_row = static_cast<float>(cy + A(1, 0) * (-h) + A(1, 1) * j);
      const std::size_t row = static_cast<std::size_t>((j + h) * t.stride);
      for (int i = 0; i < t.stride; i += 4) {
        const Lanes o = lane + static_cast<float>(i);
        const Lanes x = x_row + a00 * o, y = y_row + a10 * o;
        const LanesI x0 = __builtin_convertvector(x, LanesI), y0 = __builtin_convertvector(y, LanesI);
        const Lanes fx = x - __builtin_convertvector(x0, Lanes), fy = y - __builtin_convertvector(y0, Lanes);
        const LanesI idx = y0 * stride_px + x0;
        // Gather the cells' corners as integers, convert them four at a time.
        alignas(16) std::int32_t g[4][4];
        for (int l = 0; l < 4; ++l) {
          const std::uint8_t* q = img.data + idx[l];
          g[0][l] = q[0];
          g[1][l] = q[1];
          g[2][l] = q[stride_px];
          g[3][l] = q[stride_px + 1];
        }
        LanesI gi[4];
        std::memcpy(gi, g, sizeof g);
        const Lanes p00 = __builtin_convertvector(gi[0], Lanes), p01 = __builtin_convertvector(gi[1], Lanes);
        const Lanes p10 = __builtin_convertvector(gi[2], Lanes), p11 = __builtin_convertvector(gi[3], Lanes);
        const Lanes top = p00 + fx * (p01 - p00), bot = p10 + fx * (p11 - p10);
        const std::size_t k = row + static_cast<std::size_t>(i);
        const Lanes s = (top + fy * (bot - top)) * load(&t.mask[k]);
        ss += s;
        ss2 += s * s;
        sgx += load(&t.gx[k]) * s;
        sgy += load(&t.gy[k]) * s;
        sts += load(&t.value[k]) * s;
      }
    }
    const double mean = sum(ss) / n;
    const double var = sum(ss2) / n - mean * mean;
    if (!(var > 0.25)) return std::nullopt;
    // e = (s - mean) gain - T with gain = spread / sqrt(var), summed in closed form.
    const double gain = t.spread / std::sqrt(var);
    const double bx = gain * (sum(sgx) - mean * t.sum_gx) - t.sum_gx_t;
    const double by = gain * (sum(sgy) - mean * t.sum_gy) - t.sum_gy_t;
    // sum e^2 = gain^2 n var - 2 gain sum T s + sum T^2 (sum T = 0), and gain^2 n var = sum T^2.
    const double sse = std::max(0.0, 2.0 * t.sum_t2 - 2.0 * gain * sum(sts));
    rms = std::sqrt(sse / n);
    const Eigen::Vector2d delta = t.H_inv * Eigen::Vector2d(bx, by);
    const Eigen::Vector2d step = A * delta;
    *c -= step;
    if ((*c - start).norm() > side) return std::nullopt;
    if (step.norm() < epsilon_px) break;
  }
  return rms;
}

}  // namespace agrivo::mono
