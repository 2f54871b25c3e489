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
                                double highpass_m) {
  rows_ = cols_ = 0;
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
}

void BevRegistration::warp(const ImageViewU8& img, cv::Mat* out) const {
  const cv::Mat full(img.height, img.width, CV_8U, const_cast<std::uint8_t*>(img.data),
                     static_cast<std::size_t>(img.stride_bytes));
  cv::Mat w, mean;
  cv::remap(full, w, mapx_, mapy_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  w.convertTo(w, CV_32F);
  cv::GaussianBlur(w, w, cv::Size(5, 5), 1.0, 1.0, cv::BORDER_REFLECT);  // sensor noise
  cv::blur(w, mean, cv::Size(box_, box_), cv::Point(-1, -1), cv::BORDER_REFLECT);
  *out = w - mean;
}

bool BevRegistration::setKeyframe(const ImageViewU8& img) {
  if (!configured()) return false;
  cv::Mat kf;
  warp(img, &kf);
  kf_g_.clear();
  kf_v_.clear();
  double s2 = 0.0;
  // Keep a margin of 3 from the grid's edge.
  for (int r = 3; r < rows_ - 3; ++r) {
    for (int c = 3; c < cols_ - 3; ++c) {
      if (!valid_.at<std::uint8_t>(r, c)) continue;
      const float v = kf.at<float>(r, c);
      kf_g_.emplace_back(x_max_ - r * res_, y_max_ - c * res_);
      kf_v_.push_back(v);
      s2 += static_cast<double>(v * v);
    }
  }
  if (kf_v_.size() < 100) return false;
  kf_sigma_ = std::sqrt(s2 / static_cast<double>(kf_v_.size()));
  return kf_sigma_ > 0.5;  // grey levels: above the sensor noise's share of a box-filtered view
}

BevResult BevRegistration::align(const ImageViewU8& img, const SE2d& T_init, int iterations) {
  BevResult res;
  if (kf_v_.empty()) {
    res.message = "no keyframe";
    return res;
  }
  warp(img, &cur_);
  // Central-difference gradients along rows (x falls) and columns (y falls).
  gr_.create(rows_, cols_, CV_32F);
  gc_.create(rows_, cols_, CV_32F);
  for (int r = 0; r < rows_; ++r) {
    const float* p = cur_.ptr<float>(r);
    const float* pu = cur_.ptr<float>(std::max(0, r - 1));
    const float* pd = cur_.ptr<float>(std::min(rows_ - 1, r + 1));
    float* a = gr_.ptr<float>(r);
    float* b = gc_.ptr<float>(r);
    for (int c = 0; c < cols_; ++c) {
      a[c] = 0.5f * (pd[c] - pu[c]);
      b[c] = 0.5f * (p[std::min(cols_ - 1, c + 1)] - p[std::max(0, c - 1)]);
    }
  }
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
      auto bil = [&](const cv::Mat& m) {
        const float* a = m.ptr<float>(r0) + c0;
        const float* b = m.ptr<float>(r0 + 1) + c0;
        const float top = a[0] + fc * (a[1] - a[0]);
        const float bot = b[0] + fc * (b[1] - b[0]);
        return static_cast<double>(top + fr * (bot - top));
      };
      const double e = bil(cur_) - static_cast<double>(kf_v_[k]);
      const double dIx = -bil(gr_) * inv_res, dIy = -bil(gc_) * inv_res;
      // q(delta) = q - dt - dtheta perp(q): d r / d delta = -(dIx, dIy, -dIx qy + dIy qx).
      const Eigen::Vector3d J(-dIx, -dIy, -(-dIx * q.y() + dIy * q.x()));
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
