#include "agrivo/odometry/mono_bev.h"
#include "agrivo/odometry/lanes.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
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
  cv::Mat mapx(rows_, cols_, CV_32F), mapy(rows_, cols_, CV_32F);  // image pixel of each grid point
  valid_.create(rows_, cols_, CV_8U);
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      const Eigen::Vector3d p(x_max_ - r * res_, y_max_ - c * res_, 0.0);
      const auto uv = groundToPixel(cam, T_BS, p);
      const bool ok = uv && uv->x() >= 1.0 && uv->y() >= 1.0 && uv->x() <= cam.width - 2.0 &&
                      uv->y() <= cam.height - 2.0;
      mapx.at<float>(r, c) = ok ? static_cast<float>(uv->x()) : -10.0f;
      mapy.at<float>(r, c) = ok ? static_cast<float>(uv->y()) : -10.0f;
      valid_.at<std::uint8_t>(r, c) = ok ? 1 : 0;
    }
  }
  // The image rectangle sampled (plus the prefilter's reach); maps relative to it.
  double u0 = cam.width, v0 = cam.height, u1 = 0.0, v1 = 0.0;
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c)
      if (valid_.at<std::uint8_t>(r, c)) {
        u0 = std::min(u0, static_cast<double>(mapx.at<float>(r, c)));
        u1 = std::max(u1, static_cast<double>(mapx.at<float>(r, c)));
        v0 = std::min(v0, static_cast<double>(mapy.at<float>(r, c)));
        v1 = std::max(v1, static_cast<double>(mapy.at<float>(r, c)));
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
  // Each grid point's bilinear tap in the (continuous) low-passed rectangle: the offset of its
  // cell's top-left pixel and the fractions. Points not seen are clamped to the rectangle (they
  // enter only the high-pass's mean, as the border's values would).
  taps_.resize(static_cast<std::size_t>(rows_) * static_cast<std::size_t>(cols_));
  const float wmax = static_cast<float>(src_roi_.width) - 1.001f, hmax = static_cast<float>(src_roi_.height) - 1.001f;
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) {
      const float u = std::clamp(mapx.at<float>(r, c) - static_cast<float>(x0), 0.0f, wmax);
      const float v = std::clamp(mapy.at<float>(r, c) - static_cast<float>(y0), 0.0f, hmax);
      const int iu = static_cast<int>(u), iv = static_cast<int>(v);
      Tap& t = taps_[static_cast<std::size_t>(r * cols_ + c)];
      t.offset = iv * src_roi_.width + iu;
      t.fx = u - static_cast<float>(iu);
      t.fy = v - static_cast<float>(iv);
    }
  // The high-pass box's extent at each row and column, clamped to the grid: prefix-sum indices
  // [lo, hi) and the inverse of its length.
  const int half = box_ / 2;
  auto extent = [half](int n, std::vector<std::size_t>* lo, std::vector<std::size_t>* hi, std::vector<double>* inv) {
    lo->resize(static_cast<std::size_t>(n));
    hi->resize(static_cast<std::size_t>(n));
    inv->resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const int a = std::max(0, i - half), b = std::min(n, i + half + 1);
      (*lo)[static_cast<std::size_t>(i)] = static_cast<std::size_t>(a);
      (*hi)[static_cast<std::size_t>(i)] = static_cast<std::size_t>(b);
      (*inv)[static_cast<std::size_t>(i)] = 1.0 / (b - a);
    }
  };
  extent(cols_, &box_lo_c_, &box_hi_c_, &box_inv_c_);
  extent(rows_, &box_lo_r_, &box_hi_r_, &box_inv_r_);
}

void BevRegistration::warp(const ImageViewU8& img, cv::Mat* out) {
  const cv::Mat full(img.height, img.width, CV_8U, const_cast<std::uint8_t*>(img.data),
                     static_cast<std::size_t>(img.stride_bytes));
  // Only the image rectangle that the grid samples (with the filter's margin): converted to
  // float (no 8-bit rounding of the samples, which matters on weak texture) and low-passed
  // against aliasing (the grid samples the near ground more coarsely than the image does).
  // The buffers are members: reused from frame to frame, no allocation (and page faults).
  full(src_roi_).convertTo(roi_f_, CV_32F);
  if (prefilter_sigma_ > 0.0) {
    const int k = 2 * static_cast<int>(std::ceil(2.0 * prefilter_sigma_)) + 1;
    cv::GaussianBlur(roi_f_, roi_blur_, cv::Size(k, k), prefilter_sigma_, prefilter_sigma_, cv::BORDER_REFLECT);
  } else {
    roi_f_.copyTo(roi_blur_);
  }
  // Bilinear resampling into the grid.
  bev_.create(rows_, cols_, CV_32F);
  const int w = src_roi_.width;
  const float* src = roi_blur_.ptr<float>(0);  // continuous (allocated by GaussianBlur/copyTo)
  float* dst = bev_.ptr<float>(0);
  for (std::size_t i = 0; i < taps_.size(); ++i) {
    const Tap& t = taps_[i];
    const float* a = src + t.offset;
    const float top = a[0] + t.fx * (a[1] - a[0]);
    const float bot = a[w] + t.fx * (a[w + 1] - a[w]);
    dst[i] = top + t.fy * (bot - top);
  }
  // High-pass: minus the mean over a box of box_ x box_ grid points (the part of it inside the
  // grid): box sums along each row from the row's prefix sums, then prefix sums of those down
  // the columns, differenced over the box's rows.
  const std::size_t nc = static_cast<std::size_t>(cols_);
  row_sum_.resize(taps_.size());
  prefix_.resize(nc + 1);
  for (int r = 0; r < rows_; ++r) {
    const float* in = dst + r * cols_;
    prefix_[0] = 0.0;
    for (std::size_t c = 0; c < nc; ++c) prefix_[c + 1] = prefix_[c] + static_cast<double>(in[c]);
    float* rs = row_sum_.data() + static_cast<std::size_t>(r) * nc;
    for (std::size_t c = 0; c < nc; ++c) rs[c] = static_cast<float>(prefix_[box_hi_c_[c]] - prefix_[box_lo_c_[c]]);
  }
  col_prefix_.resize((static_cast<std::size_t>(rows_) + 1) * nc);
  std::fill(col_prefix_.begin(), col_prefix_.begin() + static_cast<std::ptrdiff_t>(nc), 0.0);
  for (std::size_t r = 0; r < static_cast<std::size_t>(rows_); ++r) {
    const double* above = col_prefix_.data() + r * nc;
    double* here = col_prefix_.data() + (r + 1) * nc;
    const float* rs = row_sum_.data() + r * nc;
    for (std::size_t c = 0; c < nc; ++c) here[c] = above[c] + static_cast<double>(rs[c]);
  }
  out->create(rows_, cols_, CV_32F);
  for (std::size_t r = 0; r < static_cast<std::size_t>(rows_); ++r) {
    const double* hi = col_prefix_.data() + box_hi_r_[r] * nc;
    const double* lo = col_prefix_.data() + box_lo_r_[r] * nc;
    const double inv_r = box_inv_r_[r];
    const float* in = dst + r * nc;
    float* o = out->ptr<float>(static_cast<int>(r));
    for (std::size_t c = 0; c < nc; ++c) o[c] = in[c] - static_cast<float>((hi[c] - lo[c]) * inv_r * box_inv_c_[c]);
  }
}

bool BevRegistration::setKeyframe(const ImageViewU8& img) {
  if (!configured()) return false;
  cv::Mat& kf = kf_bev_;
  warp(img, &kf);
  kf_.clear();
  double s2 = 0.0;
  const double inv_res = 1.0 / res_;
  // Keep a margin of 3 from the grid's edge. Gradients on the ground (grey levels / m): rows
  // run along -x, columns along -y.
  std::vector<float> mag;
  for (int r = 3; r < rows_ - 3; ++r) {
    const float* p = kf.ptr<float>(r);
    const float* pu = kf.ptr<float>(r - 1);
    const float* pd = kf.ptr<float>(r + 1);
    const std::uint8_t* ok = valid_.ptr<std::uint8_t>(r);
    for (int c = 3; c < cols_ - 3; ++c) {
      if (!ok[c]) continue;
      const float v = p[c];
      // Sobel: the centre sample's own noise, which is in the residual, is not in its gradient,
      // and the gradient's noise is 2.7x smaller than a central difference's (a noisy
      // Jacobian shortens every Gauss-Newton step: errors in variables).
      const double gx = -0.125 * inv_res *
                        static_cast<double>((pd[c - 1] + 2.0f * pd[c] + pd[c + 1]) - (pu[c - 1] + 2.0f * pu[c] + pu[c + 1]));
      const double gy = -0.125 * inv_res *
                        static_cast<double>((pu[c + 1] + 2.0f * p[c + 1] + pd[c + 1]) - (pu[c - 1] + 2.0f * p[c - 1] + pd[c - 1]));
      // Inverse compositional: the residual's Jacobian with respect to a motion delta of the
      // keyframe's ground point, B_kf(exp(delta) g) ~ B_kf(g) + J delta, with
      // exp(delta) g = g + (dx, dy) + dtheta (-gy, gx). Constant for the keyframe.
      const double x = x_max_ - r * res_, y = y_max_ - c * res_;
      kf_.push(static_cast<float>(r), static_cast<float>(c), v, static_cast<float>(gx),
               static_cast<float>(gy), static_cast<float>(-gx * y + gy * x));
      mag.push_back(static_cast<float>(gx * gx + gy * gy));
      s2 += static_cast<double>(v * v);
    }
  }
  if (kf_.size() < 100) return false;
  kf_sigma_ = std::sqrt(s2 / static_cast<double>(kf_.size()));
  if (keep_fraction_ < 1.0) {
    // Only the samples with the strongest gradients carry the alignment: keep that fraction.
    std::vector<float> sorted = mag;
    const std::size_t k = static_cast<std::size_t>((1.0 - keep_fraction_) * static_cast<double>(sorted.size()));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    const float cut = sorted[k];
    Samples kept;
    for (std::size_t i = 0; i < kf_.size(); ++i)
      if (mag[i] >= cut) kept.push(kf_.r[i], kf_.c[i], kf_.v[i], kf_.j0[i], kf_.j1[i], kf_.j2[i]);
    kf_ = std::move(kept);
  }
  // The quarter with the strongest gradients, for the first iterations: most of the
  // information (the weak gradients carry little), at a quarter of the cost.
  kf_coarse_.clear();
  if (kf_.size() >= 1600) {
    mag.resize(kf_.size());
    for (std::size_t i = 0; i < kf_.size(); ++i) mag[i] = kf_.j0[i] * kf_.j0[i] + kf_.j1[i] * kf_.j1[i];
    std::vector<float> sorted = mag;
    const std::size_t k = 3 * sorted.size() / 4;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    for (std::size_t i = 0; i < kf_.size(); ++i)
      if (mag[i] >= sorted[k]) kf_coarse_.push(kf_.r[i], kf_.c[i], kf_.v[i], kf_.j0[i], kf_.j1[i], kf_.j2[i]);
  }
  kf_.pad();
  kf_coarse_.pad();
  return kf_sigma_ > 0.5;  // grey levels: above the sensor noise's share of a box-filtered view
}

using lanes::Lanes;
using lanes::LanesI;
using lanes::load;
using lanes::sum;
using lanes::kLanes;

void BevRegistration::accumulate(const Samples& S, const float (&a)[6], float thr, Normal* ne) const {
  const float* cur = cur_.ptr<float>(0);
  const auto stride = static_cast<std::int32_t>(cur_.step1());
  const float rmax = static_cast<float>(rows_) - 2.0f, cmax = static_cast<float>(cols_) - 2.0f;
  const Lanes zero = {0, 0, 0, 0}, one = {1, 1, 1, 1};
  const Lanes vthr = zero + thr;
  constexpr std::size_t kBlock = 1024;  // float sums of at most this many samples
  double s[13] = {};
  const std::size_t n = S.size();  // a multiple of kLanes (padded)
  for (std::size_t b0 = 0; b0 < n; b0 += kBlock) {
    const std::size_t b1 = std::min(n, b0 + kBlock);
    Lanes acc[13] = {};
    for (std::size_t k = b0; k < b1; k += kLanes) {
      // Where the keyframe's sample lies in the current grid (affine in its row and column).
      const Lanes r = load(&S.r[k]), c = load(&S.c[k]);
      Lanes rr = a[0] + a[1] * r + a[2] * c;
      Lanes cc = a[3] + a[4] * r + a[5] * c;
      const LanesI inside = (rr >= 1.0f) & (cc >= 1.0f) & (rr < rmax) & (cc < cmax);
      rr = inside ? rr : one;
      cc = inside ? cc : one;
      const LanesI r0 = __builtin_convertvector(rr, LanesI), c0 = __builtin_convertvector(cc, LanesI);
      const Lanes fr = rr - __builtin_convertvector(r0, Lanes), fc = cc - __builtin_convertvector(c0, Lanes);
      const LanesI idx = r0 * stride + c0;
      Lanes p00, p01, p10, p11;  // the bilinear cell's corners: gathered
      for (std::size_t l = 0; l < kLanes; ++l) {
        const float* q = cur + idx[l];
        p00[l] = q[0];
        p01[l] = q[1];
        p10[l] = q[stride];
        p11[l] = q[stride + 1];
      }
      const Lanes top = p00 + fc * (p01 - p00), bot = p10 + fc * (p11 - p10);
      Lanes e = top + fr * (bot - top) - load(&S.v[k]);
      // Seen: inside the grid and not touching a grid point outside the image (NaN).
      const LanesI seen = inside & (e == e);
      e = seen ? e : zero;
      const Lanes ae = e < zero ? -e : e;
      const Lanes w = seen ? vthr / (ae > vthr ? ae : vthr) : zero;
      const Lanes inl = (seen & (ae <= vthr)) ? one : zero;
      const Lanes j0 = load(&S.j0[k]), j1 = load(&S.j1[k]), j2 = load(&S.j2[k]);
      const Lanes we = w * e, wj0 = w * j0, wj1 = w * j1, e2 = e * e;
      acc[0] += wj0 * j0;
      acc[1] += wj0 * j1;
      acc[2] += wj0 * j2;
      acc[3] += wj1 * j1;
      acc[4] += wj1 * j2;
      acc[5] += w * j2 * j2;
      acc[6] += we * j0;
      acc[7] += we * j1;
      acc[8] += we * j2;
      acc[9] += e2;
      acc[10] += inl * e2;
      acc[11] += seen ? one : zero;
      acc[12] += inl;
    }
    for (int q = 0; q < 13; ++q) s[q] += sum(acc[q]);
  }
  ne->H << s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5];
  ne->g = Eigen::Vector3d(s[6], s[7], s[8]);
  ne->sse = s[9];
  ne->sse_in = s[10];
  ne->n_valid = static_cast<int>(std::lround(s[11]));  // exact: integers, below 2^24 a lane
  ne->n_in = static_cast<int>(std::lround(s[12]));
}

BevResult BevRegistration::align(const ImageViewU8& img, const SE2d& T_init, int iterations) {
  BevResult res;
  if (kf_.size() == 0) {
    res.message = "no keyframe";
    return res;
  }
  warp(img, &cur_);
  // Grid points not seen in the image read as NaN, so that a bilinear sample touching one is
  // recognised by its value.
  for (int r = 0; r < rows_; ++r) {
    float* p = cur_.ptr<float>(r);
    const std::uint8_t* ok = valid_.ptr<std::uint8_t>(r);
    for (int c = 0; c < cols_; ++c)
      if (!ok[c]) p[c] = std::numeric_limits<float>::quiet_NaN();
  }
  SE2d T = T_init;
  double sigma = kf_sigma_;
  Normal ne;
  // Coarse to fine: the first iterations use the quarter of the samples with the strongest
  // gradients (the same grid, so the same basin of convergence), the last ones all of them.
  bool coarse = kf_coarse_.size() > 0;
  for (int it = 0; it < iterations; ++it) {
    ne = Normal{};
    const Samples& S = coarse ? kf_coarse_ : kf_;
    // Keyframe grid (r, c) -> current grid: g = (x_max - r res, y_max - c res) maps by T^-1
    // to q, which sits at ((x_max - qx) / res, (y_max - qy) / res); affine in (r, c).
    const SE2d Ti = T.inverse();
    const Eigen::Matrix2d R = Ti.rotation();
    const Eigen::Vector2d t = Ti.translation();
    const double inv_res = 1.0 / res_;
    const Eigen::Vector2d q0 = R * Eigen::Vector2d(x_max_, y_max_) + t;  // q of (r, c) = (0, 0)
    const float rr0 = static_cast<float>((x_max_ - q0.x()) * inv_res);
    const float cc0 = static_cast<float>((y_max_ - q0.y()) * inv_res);
    // dq/dr = -res R e_x, dq/dc = -res R e_y; d rr = -dqx / res, d cc = -dqy / res.
    const float rr_r = static_cast<float>(R(0, 0)), rr_c = static_cast<float>(R(0, 1));
    const float cc_r = static_cast<float>(R(1, 0)), cc_c = static_cast<float>(R(1, 1));
    // The residual of each sample and its Huber weight w = min(1, thr / |e|) (thr: 2 sigma of
    // the last iteration), summed into the normal equations.
    const float affine[6] = {rr0, rr_r, rr_c, cc0, cc_r, cc_c};
    accumulate(S, affine, static_cast<float>(2.0 * sigma), &ne);
    if (ne.n_valid < (coarse ? 25 : 100)) {
      res.message = "too little overlap with the keyframe";
      return res;
    }
    sigma = std::max(0.5, std::sqrt(ne.sse / ne.n_valid));
    // B_kf(exp(delta) g) = B_cur(T^-1 g) to first order: J delta = e.
    const Eigen::Vector3d d = ne.H.ldlt().solve(ne.g);
    if (!d.allFinite()) {
      res.message = "singular registration (no texture)";
      return res;
    }
    // B_cur(T^-1 exp(-delta) g') = B_kf(g'): T <- exp(delta) T.
    T = SE2d(d.x(), d.y(), d.z()) * T;
    // Converged when the step is small against the estimate's own standard deviation (the
    // residual's rms times sqrt(H^-1)): a fifth of it for the final estimate, one for the coarse
    // stage (whose answer the fine stage refines); or below 20 um and 20 urad in any case.
    const Eigen::Vector3d sd = (ne.H.inverse().diagonal() * (sigma * sigma)).cwiseSqrt();
    const double tol = coarse ? 1.0 : 0.2;
    const bool small = (d.array().abs() < tol * sd.array()).all() ||
                       (d.head<2>().norm() < 2e-5 && std::abs(d.z()) < 2e-5);
    if (coarse) {
      if (small) coarse = false;  // coarse stage converged
    } else if (small) {
      break;
    }
  }
  if (coarse) {  // the iterations ended in the coarse stage
    res.message = "bird's-eye registration did not converge";
    return res;
  }
  res.ok = true;
  res.T_kf_cur = T;
  res.pixels_valid = ne.n_valid;
  res.pixels_used = ne.n_in;
  res.rms = ne.n_in > 0 ? std::sqrt(ne.sse_in / ne.n_in) : 0.0;
  res.overlap = static_cast<double>(ne.n_valid) / static_cast<double>(kf_.count);
  // Neighbouring samples are correlated (bilinear sampling, box filter): inflate by 4. The
  // normal equations are of a left perturbation exp(delta) T; the covariance is given of the
  // right one, T exp(d), d = Ad(T^-1) delta.
  const SE2d Ti = T.inverse();
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  A.topLeftCorner<2, 2>() = Ti.rotation();
  A(0, 2) = Ti.translation().y();
  A(1, 2) = -Ti.translation().x();
  res.covariance = A * ne.H.inverse() * A.transpose() * (4.0 * res.rms * res.rms);
  res.quality = std::clamp(res.overlap * ne.n_in / std::max(1, ne.n_valid), 0.0, 1.0);
  return res;
}

}  // namespace agrivo::mono
