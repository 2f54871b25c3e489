// NCC surfaces, the validation gate, paraboloid peaks and the Lucas-Kanade refinement on
// synthetic textures with exactly known sub-pixel shifts.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>

#include <cmath>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "agrivo/odometry/stereo_direct.h"
#include "agrivo/odometry/stereo_match.h"

namespace agrivo::stereo_detail {
namespace {

/// A band-limited texture: a sum of random sinusoids, sampled at (u - sx, v - sy).
struct Texture {
  std::vector<std::array<double, 4>> waves;  // kx, ky, phase, amplitude
  explicit Texture(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ang(0, 2 * M_PI), wl(5.0, 30.0), amp(0.5, 1.0);
    for (int i = 0; i < 24; ++i) {
      const double a = ang(rng), k = 2 * M_PI / wl(rng);
      waves.push_back({k * std::cos(a), k * std::sin(a), ang(rng), amp(rng)});
    }
  }
  std::vector<std::uint8_t> image(int w, int h, double sx, double sy) const {
    std::vector<std::uint8_t> img(static_cast<std::size_t>(w) * h);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        double s = 0;
        for (const auto& wv : waves) s += wv[3] * std::sin(wv[0] * (u - sx) + wv[1] * (v - sy) + wv[2]);
        img[static_cast<std::size_t>(v) * w + u] =
            static_cast<std::uint8_t>(std::clamp(128.0 + 12.0 * s, 0.0, 255.0));
      }
    return img;
  }
};

TEST(StereoMatch, NccIsOneAtTheTrueIntegerShiftAndPeaksThere) {
  const Texture tex(3);
  const int w = 160, h = 120;
  const auto a = tex.image(w, h, 0, 0), b = tex.image(w, h, 7, -4);
  const ImageViewU8 va(a.data(), w, h), vb(b.data(), w, h);
  Template t;
  ASSERT_TRUE(cutTemplate(va, 60, 50, 31, &t));
  EXPECT_FALSE(cutTemplate(va, 140, 50, 31, &t));  // leaves the image
  ASSERT_TRUE(cutTemplate(va, 60, 50, 31, &t));
  NccSurface s;
  ASSERT_TRUE(nccSurface(t, vb, 60 - 10, 50 - 10, 21, 21, &s));
  const IntPeak p = selectPeak(s, Eigen::Vector2d(10, 10), GateOptions{0.1, 0.0});
  ASSERT_TRUE(p.valid);
  EXPECT_EQ(s.x0 + p.i - 60, 7);
  EXPECT_EQ(s.y0 + p.j - 50, -4);
  EXPECT_NEAR(p.value, 1.0, 1e-4);
  EXPECT_FALSE(p.at_border);
}

TEST(StereoMatch, SubPixelShiftsParaboloidAndRefinement) {
  const Texture tex(11);
  const int w = 160, h = 120;
  const auto a = tex.image(w, h, 0, 0);
  double worst_para = 0, worst_lk = 0;
  for (double sx : {0.0, 0.25, 0.5, 0.8}) {
    for (double sy : {0.1, 0.45, 0.7}) {
      const auto b = tex.image(w, h, 3 + sx, -2 + sy);
      const ImageViewU8 va(a.data(), w, h), vb(b.data(), w, h);
      Template t;
      ASSERT_TRUE(cutTemplate(va, 60, 45, 31, &t));
      NccSurface s;
      ASSERT_TRUE(nccSurface(t, vb, 50, 35, 21, 21, &s));
      const IntPeak p = selectPeak(s, Eigen::Vector2d(10, 10), GateOptions{});
      Eigen::Vector2d o;
      Eigen::Matrix2d A;
      double val;
      ASSERT_TRUE(paraboloidPeak(s, p.i, p.j, &o, &A, &val));
      EXPECT_GT(A.determinant(), 0.0);
      Eigen::Vector2d pos(s.x0 + p.i + o.x(), s.y0 + p.j + o.y());
      const Eigen::Vector2d truth(60 + 3 + sx, 45 - 2 + sy);
      worst_para = std::max(worst_para, (pos - truth).norm());
      ASSERT_TRUE(refineTranslation(t, vb, &pos, 10));
      worst_lk = std::max(worst_lk, (pos - truth).norm());
    }
  }
  EXPECT_LT(worst_para, 0.25);  // the paraboloid: pixel-locking bias of a few tenths at most
  EXPECT_LT(worst_lk, 0.02);    // the refinement removes it
  EXPECT_LT(worst_lk, worst_para);
}

TEST(StereoMatch, GatePrefersThePeakNearThePreviousMatchAmongCloseOnes) {
  // Two peaks 0.95 and 1.0: within the gate range the one near the expected match wins,
  // outside it (range 0.01) the highest.
  NccSurface s;
  s.x0 = s.y0 = 0;
  s.w = 21;
  s.h = 11;
  s.v.assign(static_cast<std::size_t>(s.w) * s.h, 0.0);
  auto bump = [&](int ci, int cj, double peak) {
    for (int j = 0; j < s.h; ++j)
      for (int i = 0; i < s.w; ++i) {
        const double v = peak - 0.05 * ((i - ci) * (i - ci) + (j - cj) * (j - cj));
        auto& c = s.v[static_cast<std::size_t>(j) * s.w + i];
        c = std::max(c, v);
      }
  };
  bump(4, 5, 0.95);
  bump(16, 5, 1.0);
  const IntPeak near = selectPeak(s, Eigen::Vector2d(4, 5), GateOptions{0.1, 0.02});
  EXPECT_EQ(near.i, 4);
  EXPECT_EQ(near.candidates, 2);
  EXPECT_NEAR(near.second, 1.0, 1e-9);
  const IntPeak high = selectPeak(s, Eigen::Vector2d(4, 5), GateOptions{0.01, 0.02});
  EXPECT_EQ(high.i, 16);
  EXPECT_EQ(high.candidates, 1);
  // A ramp without a maximum: the highest value, on the border.
  for (int j = 0; j < s.h; ++j)
    for (int i = 0; i < s.w; ++i) s.v[static_cast<std::size_t>(j) * s.w + i] = 0.01 * i;
  const IntPeak ramp = selectPeak(s, Eigen::Vector2d(4, 5), GateOptions{});
  EXPECT_EQ(ramp.i, s.w - 1);
  EXPECT_TRUE(ramp.at_border);
}

TEST(StereoMatch, FlatTemplateHasNoDefinedNcc) {
  std::vector<std::uint8_t> flat(100 * 100, 90);
  const ImageViewU8 v(flat.data(), 100, 100);
  Template t;
  ASSERT_TRUE(cutTemplate(v, 10, 10, 21, &t));
  EXPECT_EQ(t.stddev, 0.0);
  NccSurface s;
  ASSERT_TRUE(nccSurface(t, v, 5, 5, 11, 11, &s));
  EXPECT_FALSE(selectPeak(s, Eigen::Vector2d(5, 5), GateOptions{}).valid);
  Eigen::Vector2d pos(10, 10);
  EXPECT_FALSE(refineTranslation(t, v, &pos, 5));
}

// The direct refinement's blurred pixels of the tracked image, computed one at a time, equal
// the whole image blurred by OpenCV (borders replicated), inside and at the borders.
TEST(StereoDirect, BlurredPixelEqualsTheBlurredImage) {
  const int w = 40, h = 30;
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> grey(0, 255);
  cv::Mat img(h, w, CV_8UC1);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) img.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(grey(rng));
  const ImageViewU8 view(img.ptr<std::uint8_t>(0), w, h, static_cast<std::ptrdiff_t>(img.step[0]));
  for (const double sigma : {1.0, 2.0}) {
    const int k = 2 * static_cast<int>(std::ceil(2.5 * sigma)) + 1;
    const cv::Mat g = cv::getGaussianKernel(k, sigma, CV_32F);
    cv::Mat blurred;
    cv::sepFilter2D(img, blurred, CV_32F, g, g, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
    double worst = 0;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        worst = std::max(worst, std::abs(static_cast<double>(blurredPixel(view, g.ptr<float>(0), k, u, v) -
                                                             blurred.at<float>(v, u))));
    EXPECT_LT(worst, 1e-3) << "sigma " << sigma;
  }
  const float one = 1.0f;  // the single tap 1: no blur
  EXPECT_EQ(blurredPixel(view, &one, 1, 7, 9), static_cast<float>(img.at<std::uint8_t>(9, 7)));
  // The 2x2 block at once: the same four floats, bit for bit, inside and at the borders.
  for (const double sigma : {1.0, 2.0}) {
    const int k = 2 * static_cast<int>(std::ceil(2.5 * sigma)) + 1;
    const cv::Mat g = cv::getGaussianKernel(k, sigma, CV_32F);
    const float* gk = g.ptr<float>(0);
    for (int v = 0; v + 1 < h; ++v)
      for (int u = 0; u + 1 < w; ++u) {
        std::array<float, 4> q;
        blurredQuad(view, gk, k, u, v, &q);
        ASSERT_EQ(q[0], blurredPixel(view, gk, k, u, v)) << u << " " << v;
        ASSERT_EQ(q[1], blurredPixel(view, gk, k, u + 1, v)) << u << " " << v;
        ASSERT_EQ(q[2], blurredPixel(view, gk, k, u, v + 1)) << u << " " << v;
        ASSERT_EQ(q[3], blurredPixel(view, gk, k, u + 1, v + 1)) << u << " " << v;
      }
  }
}

}  // namespace
}  // namespace agrivo::stereo_detail
