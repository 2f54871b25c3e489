#include "agrivo/odometry/mono_bev.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "agrivo/camera/ground_plane.h"

namespace agrivo::mono {

void BevRegistration::configure(const Camera& cam, const SE3d& T_BS, double length_m,
                                double width_m, double resolution_m, double max_range_m,
                                double highpass_m, double keep_fraction, double prefilter_sigma_px) {
  rows_ = cols_ = 0;
  prefilter_sigma_ = std::max(0.0, prefilter_sigma_px);
  keep_fraction_ = std::clamp(keep_fraction, 0.01, 1.0);
  box_ = std::max(3, 2 * static_cast<int>(std::lround(0.5 * highpass_m / resolution_m)) + 1);
  // Nearest ground seen at the bottom centre of the image (5 cm in from it).
  const auto g = pixelToGround(cam, T_BS, Eigen::Vector2d(0.5 * (cam.width - 1), cam.height - 1.0));
  if (!g) return;
  const double x_min = g->x() + 0.05;
  const double x_max = std::min(x_min + length_m, max_range_m);
  if (!(x_max > x_min + 10 * resolution_m)) return;
  res_ = resolution_m;
  rows_ = static_cast<int>(std::floor((x_max - x_min) / res_));
  cols_ = static_cast<int>(std::floor(width_m / res_));
  x_max_ = x_max;
  y_max_ = 0.5 * cols_ * res_;
  mapx_.create(rows_, cols_, CV_32F);
  mapy_.create(rows_, cols_, CV_32F);
  valid_.create(rows_, cols_, CV_8U);
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      const Eigen::Vector3d p(x_max_ - r * res_, y_max_ - c * res_, 0.0);
      const auto uv = groundToPixel(cam, T_BS, p);
      const bool ok = uv && uv->x() >= 1.0 && uv->y() >= 1.0 && uv->x() <= cam.width - 2.0 &&
                      uv->y() <= cam.height - 2.0;
      mapx_.at<float>(r, c) = ok ? static_cast<float>(uv->x()) : -10.0f;
      mapy_.at<float>(r, c) = ok ? static_cast<float>(uv->y()) : -10.0f;
      valid_.at<std::uint8_t>(r, c) = ok ? 1 : 0;
    }
  }
  // The image rectangle sampled (plus the prefilter's reach); maps relative to it.
  double u0 = cam.width, v0 = cam.height, u1 = 0.0, v1 = 0.0;
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c)
      if (valid_.at<std::uint8_t>(r, c)) {
        u0 = std::min(u0, static_cast<double>(mapx_.at<float>(r, c)));
        u1 = std::max(u1, static_cast<double>(mapx_.at<float>(r, c)));
        v0 = std::min(v0, static_cast<double>(mapy_.at<float>(r, c)));
        v1 = std::max(v1, static_cast<double>(mapy_.at<float>(r, c)));
      }
  if (!(u1 >= u0 && v1 >= v0)) {
    rows_ = cols_ = 0;
    return;
  }
  const int m = 2 * static_cast<int>(std::ceil(2.0 * prefilter_sigma_)) + 2;
  const int x0 = std::max(0, static_cast<int>(std::floor(u0)) - m);
  const int y0 = std::max(0, static_cast<int>(std::floor(v0)) - m);
  const int x1 = std::min(cam.width, static_cast<int>(std::ceil(u1)) + m + 1);
  const int y1 = std::min(cam.height, static_cast<int>(std::ceil(v1)) + m + 1);
  src_roi_ = cv::Rect(x0, y0, x1 - x0, y1 - y0);
  mapx_ -= static_cast<float>(x0);
  mapy_ -= static_cast<float>(y0);
}

void BevRegistration::warp(const ImageViewU8& img, cv::Mat* out) const {
  const cv::Mat full(img.height, img.width, CV_8U, const_cast<std::uint8_t*>(img.data),
                     static_cast<std::size_t>(img.stride_bytes));
  // Only the image rectangle that the grid samples (with the filter's margin): converted to
  // float (no 8-bit rounding of the samples, which matters on weak texture) and low-passed
  // against aliasing (the grid samples the near ground more coarsely than the image does).
  cv::Mat f, w, mean;
  full(src_roi_).convertTo(f, CV_32F);
  if (prefilter_sigma_ > 0.0) {
    const int k = 2 * static_cast<int>(std::ceil(2.0 * prefilter_sigma_)) + 1;
    cv::GaussianBlur(f, f, cv::Size(k, k), prefilter_sigma_, prefilter_sigma_, cv::BORDER_REFLECT);
  }
  cv::remap(f, w, mapx_, mapy_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::blur(w, mean, cv::Size(box_, box_), cv::Point(-1, -1), cv::BORDER_REFLECT);
  *out = w - mean;
}

bool BevRegistration::setKeyframe(const ImageViewU8& img) {
  if (!configured()) return false;
  cv::Mat kf;
  warp(img, &kf);
  kf_g_.clear();
  kf_v_.clear();
  kf_d_.clear();
  double s2 = 0.0;
  const double inv_res = 1.0 / res_;
  // Keep a margin of 3 from the grid's edge. Gradients on the ground (grey levels / m): rows
  // run along -x, columns along -y.
  std::vector<float> mag;
  for (int r = 3; r < rows_ - 3; ++r) {
    const float* p = kf.ptr<float>(r);
    const float* pu = kf.ptr<float>(r - 1);
    const float* pd = kf.ptr<float>(r + 1);
    for (int c = 3; c < cols_ - 3; ++c) {
      if (!valid_.at<std::uint8_t>(r, c)) continue;
      const float v = p[c];
      const double gx = -0.5 * static_cast<double>(pd[c] - pu[c]) * inv_res;
      const double gy = -0.5 * static_cast<double>(p[c + 1] - p[c - 1]) * inv_res;
      kf_g_.emplace_back(x_max_ - r * res_, y_max_ - c * res_);
      kf_v_.push_back(v);
      kf_d_.emplace_back(gx, gy);
      mag.push_back(static_cast<float>(gx * gx + gy * gy));
      s2 += static_cast<double>(v * v);
    }
  }
  if (kf_v_.size() < 100) return false;
  kf_sigma_ = std::sqrt(s2 / static_cast<double>(kf_v_.size()));
  if (keep_fraction_ < 1.0) {
    // Only the samples with the strongest gradients carry the alignment: keep that fraction.
    std::vector<float> sorted = mag;
    const std::size_t k = static_cast<std::size_t>((1.0 - keep_fraction_) * static_cast<double>(sorted.size()));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    const float cut = sorted[k];
    std::size_t w = 0;
    for (std::size_t i = 0; i < kf_v_.size(); ++i) {
      if (mag[i] < cut) continue;
      kf_g_[w] = kf_g_[i];
      kf_v_[w] = kf_v_[i];
      kf_d_[w] = kf_d_[i];
      ++w;
    }
    kf_g_.resize(w);
    kf_v_.resize(w);
    kf_d_.resize(w);
  }
  return kf_sigma_ > 0.5;  // grey levels: above the sensor noise's share of a box-filtered view
}

BevResult BevRegistration::align(const ImageViewU8& img, const SE2d& T_init, int iterations) {
  BevResult res;
  if (kf_v_.empty()) {
    res.message = "no keyframe";
    return res;
  }
  warp(img, &cur_);
  SE2d T = T_init;
  double sigma = kf_sigma_;
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  int n_valid = 0, n_in = 0;
  double sse_in = 0.0;
  const double inv_res = 1.0 / res_;
  for (int it = 0; it < iterations; ++it) {
    const SE2d Ti = T.inverse();
    const Eigen::Matrix2d R = Ti.rotation();
    const Eigen::Vector2d t = Ti.translation();
    H.setZero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    n_valid = n_in = 0;
    sse_in = 0.0;
    double sse = 0.0;
    const double thr = 2.0 * sigma;
    for (std::size_t k = 0; k < kf_g_.size(); ++k) {
      const Eigen::Vector2d q = R * kf_g_[k] + t;
      const double rr = (x_max_ - q.x()) * inv_res, cc = (y_max_ - q.y()) * inv_res;
      if (!(rr >= 1.0 && cc >= 1.0 && rr < rows_ - 2.0 && cc < cols_ - 2.0)) continue;
      const int r0 = static_cast<int>(rr), c0 = static_cast<int>(cc);
      if (!valid_.at<std::uint8_t>(r0, c0) || !valid_.at<std::uint8_t>(r0 + 1, c0 + 1)) continue;
      const float fr = static_cast<float>(rr - r0), fc = static_cast<float>(cc - c0);
      const float* a = cur_.ptr<float>(r0) + c0;
      const float* b = cur_.ptr<float>(r0 + 1) + c0;
      const float top = a[0] + fc * (a[1] - a[0]);
      const float bot = b[0] + fc * (b[1] - b[0]);
      const double e = static_cast<double>(top + fr * (bot - top)) - static_cast<double>(kf_v_[k]);
      // The current view's gradient at q, from the keyframe's at g (B_cur(q) = B_kf(T q)):
      // grad_q = R_kf_cur^T grad_kf = R grad_kf, exact at the solution; the residual is exact,
      // so the minimum is the same as with the current view's own gradients.
      const Eigen::Vector2d dI = R * kf_d_[k];
      // q(delta) = q - dt - dtheta perp(q): d r / d delta = -(dIx, dIy, -dIx qy + dIy qx).
      const Eigen::Vector3d J(-dI.x(), -dI.y(), -(-dI.x() * q.y() + dI.y() * q.x()));
      const double ae = std::abs(e);
      const double w = ae <= thr ? 1.0 : thr / ae;
      H += w * J * J.transpose();
      g += w * J * e;
      sse += e * e;
      ++n_valid;
      if (ae <= thr) {
        ++n_in;
        sse_in += e * e;
      }
    }
    if (n_valid < 100) {
      res.message = "too little overlap with the keyframe";
      return res;
    }
    sigma = std::max(0.5, std::sqrt(sse / n_valid));
    const Eigen::Vector3d d = H.ldlt().solve(-g);
    if (!d.allFinite()) {
      res.message = "singular registration (no texture)";
      return res;
    }
    T = T * SE2d(d.x(), d.y(), d.z());
    if (d.head<2>().norm() < 2e-5 && std::abs(d.z()) < 2e-5) break;
  }
  res.ok = true;
  res.T_kf_cur = T;
  res.pixels_valid = n_valid;
  res.pixels_used = n_in;
  res.rms = n_in > 0 ? std::sqrt(sse_in / n_in) : 0.0;
  res.overlap = static_cast<double>(n_valid) / static_cast<double>(kf_g_.size());
  // Neighbouring samples are correlated (bilinear sampling, box filter): inflate by 4.
  res.covariance = H.inverse() * (4.0 * res.rms * res.rms);
  res.quality = std::clamp(res.overlap * n_in / std::max(1, n_valid), 0.0, 1.0);
  return res;
}

}  // namespace agrivo::mono
