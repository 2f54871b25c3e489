// Tests of the photo material (texture bombing) with the shared CC0 textures.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "agrivo/core/error.h"
#include "agrivo/sim/material_library.h"
#include "test_paths.h"

namespace agrivo::sim {
namespace {

cv::Mat loadTexture(const std::string& relative) {
  const std::filesystem::path p = test::sharedData() / relative;
  if (!std::filesystem::exists(p)) return {};
  return cv::imread(p.string(), cv::IMREAD_UNCHANGED);
}

std::vector<float> albedoTile(const Material& m, double x0, double y0, double t, int n) {
  std::vector<float> a(static_cast<std::size_t>(n) * n), h(a.size());
  m.fillTile({x0, y0, t, n}, a.data(), h.data());
  return a;
}

double meanOf(const std::vector<float>& v) {
  double s = 0.0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double stdOf(const std::vector<float>& v) {
  const double m = meanOf(v);
  double s = 0.0;
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

double ncc(const std::vector<float>& a, const std::vector<float>& b) {
  const double ma = meanOf(a), mb = meanOf(b);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double da = static_cast<double>(a[k]) - ma, db = static_cast<double>(b[k]) - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  return sab / std::sqrt(saa * sbb);
}

double photoLinearMean(const cv::Mat& photo) {
  double s = 0.0;
  for (int r = 0; r < photo.rows; ++r) {
    for (int c = 0; c < photo.cols; ++c) s += srgbToLinear(photo.at<std::uint8_t>(r, c));
  }
  return s / (photo.rows * photo.cols);
}

TEST(MaterialPhoto, SrgbCurve) {
  EXPECT_DOUBLE_EQ(srgbToLinear(0.0), 0.0);
  EXPECT_NEAR(srgbToLinear(255.0), 1.0, 1e-12);
  EXPECT_NEAR(srgbToLinear(128.0), 0.2158605, 1e-6);
  EXPECT_NEAR(srgbToLinear(10.0), 10.0 / 255.0 / 12.92, 1e-12);
}

TEST(MaterialPhoto, NoRepetitionAndTheHistogramOfThePhoto) {
  for (const char* file : {"textures/skimage-cc0/grass.png", "textures/skimage-cc0/gravel.png",
                           "textures/skimage-cc0/brick.png"}) {
    SCOPED_TRACE(file);
    const cv::Mat photo = loadTexture(file);
    if (photo.empty()) GTEST_SKIP() << "missing shared texture " << file;
    ASSERT_EQ(photo.type(), CV_8UC1);
    const double mpp = 0.5e-3;  // the 512 px photo covers 0.256 m
    const MaterialPtr m = makePhotoMaterial(photo, mpp, 42);
    EXPECT_EQ(m->name(), "photo");
    EXPECT_DOUBLE_EQ(m->finestTexel(), 0.5 * mpp);
    const int n = 250;  // 0.5 m patches at 2 mm texels
    const double t = 0.002;
    const std::vector<float> a = albedoTile(*m, 0.0, 0.0, t, n);
    const std::vector<float> b = albedoTile(*m, 7.3, -4.1, t, n);
    const std::vector<float> c = albedoTile(*m, 0.256, 0.0, t, n);  // one photo width over
    EXPECT_LT(std::abs(ncc(a, b)), 0.5);
    EXPECT_LT(std::abs(ncc(a, c)), 0.5);  // a plain tiling would give 1 here
    const double photo_mean = photoLinearMean(photo);
    EXPECT_NEAR(meanOf(a), photo_mean, 0.05 * photo_mean);
    EXPECT_NEAR(meanOf(b), photo_mean, 0.05 * photo_mean);
    // Texture kept: the std of the fine material is comparable to the photo's.
    const std::vector<float> fine = albedoTile(*m, 1.0, 1.0, mpp, 256);
    cv::Mat1f lin(photo.rows, photo.cols);
    for (int r = 0; r < photo.rows; ++r) {
      for (int col = 0; col < photo.cols; ++col) {
        lin(r, col) = static_cast<float>(srgbToLinear(photo.at<std::uint8_t>(r, col)));
      }
    }
    cv::Scalar pm, ps;
    cv::meanStdDev(lin, pm, ps);
    EXPECT_GT(stdOf(fine), 0.6 * ps[0]);
    EXPECT_LT(stdOf(fine), 1.4 * ps[0]);
  }
}

TEST(MaterialPhoto, CoarseTileIsTheBoxAverageOfTheFineTile) {
  const cv::Mat photo = loadTexture("textures/skimage-cc0/gravel.png");
  if (photo.empty()) GTEST_SKIP() << "missing shared texture";
  const double mpp = 0.5e-3;
  const MaterialPtr m = makePhotoMaterial(photo, mpp, 5);
  for (const double t : {mpp, 4 * mpp}) {
    const int nc = 64;
    const std::vector<float> fine = albedoTile(*m, 0.3, 0.2, t, 2 * nc);
    const std::vector<float> coarse = albedoTile(*m, 0.3, 0.2, 2 * t, nc);
    double s = 0.0;
    for (int j = 0; j < nc; ++j) {
      for (int i = 0; i < nc; ++i) {
        const auto f = [&](int a, int b) -> double {
          return fine[static_cast<std::size_t>(2 * j + b) * 2 * nc + 2 * i + a];
        };
        const double d = 0.25 * (f(0, 0) + f(1, 0) + f(0, 1) + f(1, 1)) -
                         static_cast<double>(coarse[static_cast<std::size_t>(j) * nc + i]);
        s += d * d;
      }
    }
    const double rms = std::sqrt(s / (nc * nc));
    // Trilinear mip sampling is an approximation of the box: a fraction of the texture's std.
    EXPECT_LT(rms, 0.35 * stdOf(coarse)) << "t=" << t;
  }
}

TEST(MaterialPhoto, ColourFieldPhoto) {
  const cv::Mat photo = loadTexture("textures/cwfid-field/images/001_image.png");
  if (photo.empty()) GTEST_SKIP() << "missing shared field photo";
  ASSERT_EQ(photo.channels(), 3);
  // CWFID: 1296 px across about 0.5 m of the carrot field (~0.4 mm per pixel).
  const MaterialPtr m = makePhotoMaterial(photo, 0.4e-3, 1);
  const std::vector<float> a = albedoTile(*m, 0.0, 0.0, 0.002, 200);
  EXPECT_GT(stdOf(a), 0.005);
  for (float v : a) {
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 1.0f);
  }
  EXPECT_THROW(makePhotoMaterial(cv::Mat(), 1e-3, 1), InvalidArgument);
  EXPECT_THROW(makePhotoMaterial(photo, 0.0, 1), InvalidArgument);
}

}  // namespace
}  // namespace agrivo::sim
