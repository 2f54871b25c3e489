// A photo tiled over the plane by texture bombing (see makePhotoMaterial in
// material_library.h): cells of a jittered grid (cell size C) each show the photo around a
// random patch centre, rotated by a random angle and optionally mirrored, weighted by
// w(d) = cos^2(pi dx / 2C) cos^2(pi dy / 2C) (|dx|, |dy| < C, d = point - cell centre).
// Blend: mean + sum w (s - mean) / sqrt(sum w^2), which keeps the mean and, for
// uncorrelated patches, the variance of the photo. Samples are trilinear in the photo's mip
// pyramid at level log2(texel / metres_per_pixel), i.e. at the texel's footprint.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "agrivo/core/check.h"
#include "agrivo/core/error.h"
#include "agrivo/sim/material_library.h"

namespace agrivo::sim {

double srgbToLinear(double v8) {
  const double v = std::clamp(v8 / 255.0, 0.0, 1.0);
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

namespace {

cv::Mat1f linearLuminance(const cv::Mat& photo) {
  if (photo.empty()) throw InvalidArgument("makePhotoMaterial: empty photo");
  if (photo.depth() != CV_8U) throw InvalidArgument("makePhotoMaterial: photo must be 8-bit");
  const int ch = photo.channels();
  if (ch != 1 && ch != 3 && ch != 4) {
    throw InvalidArgument("makePhotoMaterial: photo must have 1, 3 or 4 channels");
  }
  float lut[256];
  for (int v = 0; v < 256; ++v) lut[v] = static_cast<float>(srgbToLinear(v));
  cv::Mat1f out(photo.rows, photo.cols);
  for (int r = 0; r < photo.rows; ++r) {
    const std::uint8_t* p = photo.ptr<std::uint8_t>(r);
    float* o = out.ptr<float>(r);
    for (int c = 0; c < photo.cols; ++c) {
      if (ch == 1) {
        o[c] = lut[p[c]];
      } else {  // OpenCV's BGR(A) order; Rec. 709 luminance of linear RGB
        const std::uint8_t* q = p + static_cast<std::ptrdiff_t>(c) * ch;
        o[c] = 0.0722f * lut[q[0]] + 0.7152f * lut[q[1]] + 0.2126f * lut[q[2]];
      }
    }
  }
  return out;
}

class PhotoMaterial final : public Material {
 public:
  PhotoMaterial(const cv::Mat& photo, const PhotoParams& p, std::uint64_t seed)
      : p_(p), seed_(seed) {
    if (!(p.metres_per_pixel > 0.0)) {
      throw InvalidArgument("PhotoParams::metres_per_pixel must be > 0");
    }
    if (!(p.patch_fraction > 0.05 && p.patch_fraction <= 1.0)) {
      throw InvalidArgument("PhotoParams::patch_fraction must be in (0.05, 1]");
    }
    cv::Mat1f level = linearLuminance(photo);
    if (std::min(level.rows, level.cols) < 16) {
      throw InvalidArgument("makePhotoMaterial: photo smaller than 16 x 16");
    }
    mean_ = cv::mean(level)[0];
    const double min_side = std::min(level.rows, level.cols);
    patch_radius_px_ = 0.5 * p.patch_fraction * min_side;
    cell_m_ = patch_radius_px_ * p.metres_per_pixel / std::sqrt(2.0);
    levels_.push_back(level);
    while (std::min(levels_.back().rows, levels_.back().cols) >= 8) {
      cv::Mat1f next;
      cv::resize(levels_.back(), next,
                 cv::Size((levels_.back().cols + 1) / 2, (levels_.back().rows + 1) / 2), 0, 0,
                 cv::INTER_AREA);
      levels_.push_back(next);
    }
    height_lo_ = -std::abs(p.height_per_albedo_m) * std::max(mean_, 1.0 - mean_);
    height_hi_ = -height_lo_;
  }

  std::string name() const override { return "photo"; }
  double finestTexel() const override { return 0.5 * p_.metres_per_pixel; }
  double minHeight() const override { return height_lo_ - kHeightBoundMargin; }
  double maxHeight() const override { return height_hi_ + kHeightBoundMargin; }

  void fillTile(const TileRequest& req, float* albedo, float* height) const override {
    AGRIVO_CHECK(req.n > 0 && req.texel_m > 0.0, "invalid TileRequest");
    // 2 x 2 sub-samples per texel (spacing t / 2) at the level whose pixel is t / 2: the
    // texel box convolved with a bilinear tent of half its size.
    const double lod = std::clamp(std::log2(0.5 * req.texel_m / p_.metres_per_pixel), 0.0,
                                  static_cast<double>(levels_.size() - 1));
    const double q = 0.25 * req.texel_m;
    const int l0 = static_cast<int>(std::floor(lod));
    const int l1 = std::min(l0 + 1, static_cast<int>(levels_.size()) - 1);
    const float fl = static_cast<float>(lod - l0);
    const double c = cell_m_;
    const double inv_mpp = 1.0 / p_.metres_per_pixel;
    for (int j = 0; j < req.n; ++j) {
      const double y = req.y0 + (j + 0.5) * req.texel_m;
      const auto cj = static_cast<std::int64_t>(std::floor(y / c));
      for (int i = 0; i < req.n; ++i) {
        const double x = req.x0 + (i + 0.5) * req.texel_m;
        const auto ci = static_cast<std::int64_t>(std::floor(x / c));
        double sum = 0.0, sum_w2 = 0.0;
        for (std::int64_t b = cj - 1; b <= cj + 1; ++b) {
          for (std::int64_t a = ci - 1; a <= ci + 1; ++a) {
            const Cell cell = cellAt(a, b);
            const double dx = x - cell.x, dy = y - cell.y;
            if (std::abs(dx) >= c || std::abs(dy) >= c) continue;
            const double wx = std::cos(0.5 * std::numbers::pi * dx / c);
            const double wy = std::cos(0.5 * std::numbers::pi * dy / c);
            const double w = wx * wx * wy * wy;
            if (w <= 0.0) continue;
            // Photo pixel coordinates of the point: rotate/flip the offset into the patch.
            const double fx = cell.flip ? -dx : dx;
            const double u = cell.u + (cell.cos_t * fx - cell.sin_t * dy) * inv_mpp;
            const double v = cell.v + (cell.sin_t * fx + cell.cos_t * dy) * inv_mpp;
            // The sub-sample offsets (+-q, +-q), rotated and mirrored like the patch.
            const double ax = (cell.flip ? -q : q) * inv_mpp;
            const double ay = q * inv_mpp;
            const double du1 = cell.cos_t * ax - cell.sin_t * ay,
                         dv1 = cell.sin_t * ax + cell.cos_t * ay;
            const double du2 = cell.cos_t * ax + cell.sin_t * ay,
                         dv2 = cell.sin_t * ax - cell.cos_t * ay;
            const auto at = [&](int l) {
              return sample(l, u + du1, v + dv1) + sample(l, u - du1, v - dv1) +
                     sample(l, u + du2, v + dv2) + sample(l, u - du2, v - dv2);
            };
            float s = at(l0);
            if (l1 != l0 && fl > 1e-3f) s += fl * (at(l1) - s);
            sum += w * (0.25 * static_cast<double>(s) - mean_);
            sum_w2 += w * w;
          }
        }
        const double a = sum_w2 > 0.0 ? mean_ + sum / std::sqrt(sum_w2) : mean_;
        const std::size_t k = static_cast<std::size_t>(j) * req.n + i;
        albedo[k] = static_cast<float>(std::clamp(a, 0.0, 1.0));
        height[k] = static_cast<float>(
            std::clamp(p_.height_per_albedo_m * (a - mean_), height_lo_, height_hi_));
      }
    }
  }

 private:
  struct Cell {
    double x, y;          // jittered centre (m)
    double u, v;          // patch centre in level-0 pixels
    double cos_t, sin_t;  // patch rotation
    bool flip;            // mirrored
  };

  Cell cellAt(std::int64_t a, std::int64_t b) const {
    CellRng rng(hash2(mix64(seed_ ^ 0x9407ULL), a, b));
    Cell cell;
    cell.x = (static_cast<double>(a) + 0.5 + rng.uniform(-0.25, 0.25)) * cell_m_;
    cell.y = (static_cast<double>(b) + 0.5 + rng.uniform(-0.25, 0.25)) * cell_m_;
    const cv::Mat1f& l = levels_.front();
    const double r = patch_radius_px_;
    cell.u = rng.uniform(r, std::max(r, l.cols - r));
    cell.v = rng.uniform(r, std::max(r, l.rows - r));
    const double angle = p_.random_rotation ? rng.uniform(0.0, 2.0 * std::numbers::pi)
                                            : 0.5 * std::numbers::pi * rng.uniformInt(0, 3);
    cell.cos_t = std::cos(angle);
    cell.sin_t = std::sin(angle);
    cell.flip = p_.random_flip && rng.uniform() < 0.5;
    return cell;
  }

  // Bilinear sample of level l at level-0 pixel coordinates (u, v) (pixel centres at ints).
  float sample(int l, double u, double v) const {
    const cv::Mat1f& m = levels_[static_cast<std::size_t>(l)];
    const double scale = std::ldexp(1.0, -l);
    const double ul = std::clamp((u + 0.5) * scale - 0.5, 0.0, m.cols - 1.0);
    const double vl = std::clamp((v + 0.5) * scale - 0.5, 0.0, m.rows - 1.0);
    const int u0 = std::min(static_cast<int>(ul), m.cols - 2);
    const int v0 = std::min(static_cast<int>(vl), m.rows - 2);
    const float fu = static_cast<float>(ul - u0), fv = static_cast<float>(vl - v0);
    const float* r0 = m.ptr<float>(v0);
    const float* r1 = m.ptr<float>(v0 + 1);
    const float top = r0[u0] + fu * (r0[u0 + 1] - r0[u0]);
    const float bot = r1[u0] + fu * (r1[u0 + 1] - r1[u0]);
    return top + fv * (bot - top);
  }

  PhotoParams p_;
  std::uint64_t seed_;
  std::vector<cv::Mat1f> levels_;
  double mean_ = 0.5;
  double patch_radius_px_ = 0.0;
  double cell_m_ = 0.0;
  double height_lo_ = 0.0, height_hi_ = 0.0;
};

}  // namespace

MaterialPtr makePhotoMaterial(const cv::Mat& photo, const PhotoParams& params, std::uint64_t seed) {
  return std::make_shared<PhotoMaterial>(photo, params, seed);
}

MaterialPtr makePhotoMaterial(const cv::Mat& photo, double metres_per_pixel, std::uint64_t seed) {
  PhotoParams p;
  p.metres_per_pixel = metres_per_pixel;
  return makePhotoMaterial(photo, p, seed);
}

}  // namespace agrivo::sim
