#include "agrivo/odometry/stereo_direct.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace agrivo::stereo_detail {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

float blurredPixel(const ImageViewU8& img, const float* g, int k, int x, int y) {
  const int r = k / 2;
  float out = 0.0f;
  if (x >= r && y >= r && x + r < img.width && y + r < img.height) {
    for (int j = 0; j < k; ++j) {
      const std::uint8_t* row = img.row(y - r + j) + (x - r);
      float h = 0.0f;
      for (int i = 0; i < k; ++i) h += g[i] * static_cast<float>(row[i]);
      out += g[j] * h;
    }
  } else {
    for (int j = 0; j < k; ++j) {
      const std::uint8_t* row = img.row(std::clamp(y - r + j, 0, img.height - 1));
      float h = 0.0f;
      for (int i = 0; i < k; ++i) h += g[i] * static_cast<float>(row[std::clamp(x - r + i, 0, img.width - 1)]);
      out += g[j] * h;
    }
  }
  return out;
}

void blurredQuad(const ImageViewU8& img, const float* g, int k, int x, int y, std::array<float, 4>* out) {
  const int r = k / 2;
  if (!(x >= r && y >= r && x + 1 + r < img.width && y + 1 + r < img.height) || k > 31) {
    *out = {blurredPixel(img, g, k, x, y), blurredPixel(img, g, k, x + 1, y), blurredPixel(img, g, k, x, y + 1),
            blurredPixel(img, g, k, x + 1, y + 1)};
    return;
  }
  // The k + 1 rows' horizontal sums at x and x + 1, each in blurredPixel's order, then the
  // vertical sums of rows 0..k-1 (y) and 1..k (y + 1), also in its order: the same floats.
  float h0[32], h1[32];
  for (int j = 0; j <= k; ++j) {
    const std::uint8_t* row = img.row(y - r + j) + (x - r);
    float a = 0.0f, b = 0.0f;
    for (int i = 0; i < k; ++i) {
      a += g[i] * static_cast<float>(row[i]);
      b += g[i] * static_cast<float>(row[i + 1]);
    }
    h0[j] = a;
    h1[j] = b;
  }
  float o00 = 0.0f, o10 = 0.0f, o01 = 0.0f, o11 = 0.0f;
  for (int j = 0; j < k; ++j) {
    o00 += g[j] * h0[j];
    o10 += g[j] * h1[j];
    o01 += g[j] * h0[j + 1];
    o11 += g[j] * h1[j + 1];
  }
  *out = {o00, o10, o01, o11};
}

namespace {

constexpr int kReduce = 4;  // the low-pass is taken on the image reduced this many times

// The two stages of the band-pass (DirectOptions::smooth_sigma, highpass_sigma):
// - blurStage: the image as float, blurred by the Gaussian of sigma px (blurKernel; none for
//   sigma <= 0); the tracked frame computes only the pixels its points need (blurredPixel);
// - lowStage, small (when highpass > 0): its low-pass of highpass px, taken on the image
//   reduced 4x (area average, then a Gaussian of highpass / 4): the same low-pass to within a
//   fraction of a grey level at a tenth of the cost. The band-passed image is blurred minus
//   small enlarged bilinearly (lowAt, at the points alone).
// The buffers are kept by the caller, so that no frame allocates them again.
// The Gaussian of the blur (DirectOptions::smooth_sigma; the single tap 1 for none).
std::vector<float> blurKernel(double sigma) {
  if (!(sigma > 0)) return {1.0f};
  const int k = 2 * static_cast<int>(std::ceil(2.5 * sigma)) + 1;
  const cv::Mat g = cv::getGaussianKernel(k, sigma, CV_32F);
  return std::vector<float>(g.ptr<float>(0), g.ptr<float>(0) + k);
}

void blurStage(const ImageViewU8& img, const std::vector<float>& kernel, cv::Mat* blurred) {
  const cv::Mat in(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.data),
                   static_cast<std::size_t>(img.stride_bytes));
  if (kernel.size() > 1) {
    // Straight from 8 bits to float (one pass fewer than converting, then blurring).
    const cv::Mat g(static_cast<int>(kernel.size()), 1, CV_32F, const_cast<float*>(kernel.data()));
    cv::sepFilter2D(in, *blurred, CV_32F, g, g, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  } else {
    in.convertTo(*blurred, CV_32F);
  }
}

void lowStage(const ImageViewU8& img, double highpass, cv::Mat* small) {
  const cv::Mat in(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.data),
                   static_cast<std::size_t>(img.stride_bytes));
  if (highpass > 0) {
    const int sw = (img.width + kReduce - 1) / kReduce, sh = (img.height + kReduce - 1) / kReduce;
    if (img.width % kReduce == 0 && img.height % kReduce == 0) {
      // Area average of 4x4 blocks of the 8-bit image (exact sums).
      small->create(sh, sw, CV_32F);
      thread_local std::vector<std::uint16_t> col;
      col.resize(static_cast<std::size_t>(img.width));
      for (int y = 0; y < sh; ++y) {
        std::fill(col.begin(), col.end(), std::uint16_t{0});
        for (int r = 0; r < kReduce; ++r) {
          const std::uint8_t* row = img.row(kReduce * y + r);
          for (int x = 0; x < img.width; ++x) col[static_cast<std::size_t>(x)] += row[x];
        }
        float* o = small->ptr<float>(y);
        for (int x = 0; x < sw; ++x) {
          const std::uint16_t* c = col.data() + kReduce * x;
          int sum = 0;
          for (int i = 0; i < kReduce; ++i) sum += c[i];
          o[x] = static_cast<float>(sum) * (1.0f / (kReduce * kReduce));
        }
      }
    } else {
      cv::Mat f;
      in.convertTo(f, CV_32F);
      cv::resize(f, *small, cv::Size(sw, sh), 0, 0, cv::INTER_AREA);
    }
    const double s = std::sqrt(std::max(highpass * highpass / (kReduce * kReduce) - 0.25, 0.25));
    cv::GaussianBlur(*small, *small, cv::Size(0, 0), s, s, cv::BORDER_REPLICATE);
  }
}

// Bilinear interpolation in a float image from the cell at (x0, y0), at offsets (ax, ay) in
// [0, 1]; the caller keeps the cell inside the image.
inline double bilinearCell(const cv::Mat& img, int x0, int y0, double ax, double ay) {
  const float* r0 = img.ptr<float>(y0) + x0;
  const float* r1 = img.ptr<float>(y0 + 1) + x0;
  const double a00 = r0[0], a10 = r0[1], a01 = r1[0], a11 = r1[1];
  const double top = a00 + ax * (a10 - a00);
  const double bot = a01 + ax * (a11 - a01);
  return top + ay * (bot - top);
}

// The low-pass at full-resolution pixel (x, y): small enlarged bilinearly (pixel centres
// aligned, the border replicated), as cv::resize with INTER_LINEAR maps it.
inline double lowAt(const cv::Mat& small, double x, double y) {
  const double sx = std::clamp((x + 0.5) * (1.0 / kReduce) - 0.5, 0.0, small.cols - 1.0);
  const double sy = std::clamp((y + 0.5) * (1.0 / kReduce) - 0.5, 0.0, small.rows - 1.0);
  const int x0 = std::min(static_cast<int>(sx), small.cols - 2), y0 = std::min(static_cast<int>(sy), small.rows - 2);
  return bilinearCell(small, x0, y0, sx - x0, sy - y0);
}

struct StereoPoint {
  bool ok = false;
  bool at_edge = false;  // failed with the highest ZNCC on the first or last candidate
  double d = 0;  // disparity without the principal-point offset
};

// Disparity of the window centred at (u, v) of the left image.
StereoPoint matchPoint(const ImageViewU8& L, const ImageViewU8& R, int u, int v, double off, double d_lo,
                       double d_hi, const DirectOptions& o) {
  StereoPoint out;
  const int h = o.stereo_window / 2, n = o.stereo_window;
  const int np = n * n;
  // Texture of the left window along the row (the disparity's direction).
  double gxx = 0;
  for (int dy = -h; dy <= h; ++dy) {
    const std::uint8_t* row = L.row(v + dy);
    for (int dx = -h; dx <= h; ++dx) {
      const double gx = 0.5 * (row[u + dx + 1] - row[u + dx - 1]);
      gxx += gx * gx;
    }
  }
  // Texture along the row (the disparity's direction): at least 3 grey / px rms.
  if (!(gxx >= 9.0 * np)) return out;
  // Candidate centres in the right image.
  // (The refinement below reads up to 1.5 px of shift, 1 px of gradient and 1 px of
  // interpolation beyond the window: 4 px of margin on each side.)
  const int xr_lo = std::max(h + 4, static_cast<int>(std::floor(u - d_hi - off)));
  const int xr_hi = std::min(R.width - h - 5, static_cast<int>(std::ceil(u - d_lo - off)));
  if (xr_hi - xr_lo < 2) return out;
  const int nc = xr_hi - xr_lo + 1;
  // ZNCC of every candidate: window sums of R and R^2 by sliding column sums, the cross sums
  // R . T accumulated for all candidates at once (contiguous, vectorised). In float, whose
  // sums of these integer products are exact up to 2^24 (windows up to 15 px).
  thread_local std::vector<double> ncc;
  thread_local std::vector<float> acc, col1, col2, rf;
  ncc.resize(static_cast<std::size_t>(nc));
  acc.assign(static_cast<std::size_t>(nc), 0.0f);
  const int span = nc + n - 1;
  col1.assign(static_cast<std::size_t>(span), 0.0f);
  col2.assign(static_cast<std::size_t>(span), 0.0f);
  rf.resize(static_cast<std::size_t>(span));
  std::int64_t St = 0, Stt = 0;
  for (int dy = -h; dy <= h; ++dy) {
    const std::uint8_t* rrow = R.row(v + dy) + (xr_lo - h);
    const std::uint8_t* lrow = L.row(v + dy) + (u - h);
    float* rfp = rf.data();
    float* c1 = col1.data();
    float* c2 = col2.data();
    for (int x = 0; x < span; ++x) {
      const auto r = static_cast<float>(rrow[x]);
      rfp[x] = r;
      c1[x] += r;
      c2[x] += r * r;
    }
    for (int dx = 0; dx < n; ++dx) {
      const std::int32_t t = lrow[dx];
      St += t;
      Stt += t * t;
      const auto tf = static_cast<float>(t);
      const float* rr = rfp + dx;
      float* a = acc.data();
      for (int c = 0; c < nc; ++c) a[c] += rr[c] * tf;
    }
  }
  const double var_t = static_cast<double>(np * Stt - St * St);
  if (!(var_t > 0.5)) return out;
  // Window sums of R and R^2: the column sums added over the window's width, for all
  // candidates at once (vectorised; float sums exact as above).
  thread_local std::vector<float> ws1, ws2;
  ws1.assign(static_cast<std::size_t>(nc), 0.0f);
  ws2.assign(static_cast<std::size_t>(nc), 0.0f);
  for (int dx = 0; dx < n; ++dx) {
    const float* a1 = col1.data() + dx;
    const float* a2 = col2.data() + dx;
    float* s1 = ws1.data();
    float* s2 = ws2.data();
    for (int c = 0; c < nc; ++c) {
      s1[c] += a1[c];
      s2[c] += a2[c];
    }
  }
  // Each candidate's key ncc |ncc| var_t = num |num| / var_r: the ZNCC's order without a
  // square root per candidate (-4 var_t, i.e. ZNCC -2, where R has no variance); the ZNCC
  // itself only for the peak and its neighbours.
  const auto Std = static_cast<double>(St);
  for (int c = 0; c < nc; ++c) {
    const std::size_t k = static_cast<std::size_t>(c);
    const auto S = static_cast<double>(ws1[k]);
    const auto SS = static_cast<double>(ws2[k]);
    const double var_r = np * SS - S * S;
    const double num = np * static_cast<double>(acc[k]) - S * Std;
    ncc[k] = var_r > 0.5 ? num * std::abs(num) / var_r : -4.0 * var_t;
  }
  const auto toNcc = [var_t](double key) { return std::copysign(std::sqrt(std::abs(key) / var_t), key); };
  int best = 0;
  for (int c = 1; c < nc; ++c)
    if (ncc[static_cast<std::size_t>(c)] > ncc[static_cast<std::size_t>(best)]) best = c;
  const double pv = toNcc(ncc[static_cast<std::size_t>(best)]);
  if (best == 0 || best == nc - 1) {
    out.at_edge = true;
    return out;
  }
  if (pv < o.min_stereo_ncc) return out;
  // Uniqueness: the best other local maximum well below (ZNCC pv - margin, as a key).
  const double lim = pv - o.min_peak_margin, lim_key = lim * std::abs(lim) * var_t;
  for (int c = 1; c + 1 < nc; ++c) {
    if (std::abs(c - best) <= 1) continue;
    const double x = ncc[static_cast<std::size_t>(c)];
    if (x >= ncc[static_cast<std::size_t>(c - 1)] && x >= ncc[static_cast<std::size_t>(c + 1)] && x > lim_key)
      return out;
  }
  const double ym = toNcc(ncc[static_cast<std::size_t>(best - 1)]), y0 = pv,
               yp = toNcc(ncc[static_cast<std::size_t>(best + 1)]);
  const double den = ym - 2 * y0 + yp;
  double s = den < 0 ? 0.5 * (ym - yp) / den : 0.0;
  s = std::clamp(s, -0.5, 0.5);
  const double xr0 = xr_lo + best;
  // 1-D Lucas-Kanade with gain and bias, symmetric: R(x_r + s / 2) = a L(x_l - s / 2) + b,
  // both rows interpolated at the same fractional phase at the solution, so that the
  // smoothing of linear interpolation is the same on both sides and biases no disparity.
  // s is the same for every pixel of the window, so each row's interpolation has one phase on
  // each side: the rows are interpolated once per iteration (with one column of margin for
  // the central-difference gradient), in float, and the normal equations' sums kept per
  // column of the window (lanes without a dependency between them: vectorised), then added
  // up in double.
  double a = 1, b = 0;
  bool converged = false;
  float rv[64], lv[64];  // stereo_window + 2 <= 33 (StereoDownOptions::Check)
  float q[8][32];        // per column: s00, s01, s02, s11, s12, g0, g1, g2
  for (int it = 0; it < 8; ++it) {
    const double xr_s = xr0 + 0.5 * s, xl_s = u - 0.5 * s;
    const double fr = std::floor(xr_s), fl = std::floor(xl_s);
    const auto ar = static_cast<float>(xr_s - fr), al = static_cast<float>(xl_s - fl);
    const auto af = static_cast<float>(a), bf = static_cast<float>(b);
    const int ir = static_cast<int>(fr) - h - 1, il = static_cast<int>(fl) - h - 1;
    for (auto& lane : q) std::fill(lane, lane + n, 0.0f);
    for (int dy = -h; dy <= h; ++dy) {
      const std::uint8_t* rr = R.row(v + dy) + ir;
      const std::uint8_t* lr = L.row(v + dy) + il;
      for (int k = 0; k < n + 2; ++k) {
        const auto r0 = static_cast<float>(rr[k]), r1 = static_cast<float>(rr[k + 1]);
        const auto l0 = static_cast<float>(lr[k]), l1 = static_cast<float>(lr[k + 1]);
        rv[k] = r0 + ar * (r1 - r0);
        lv[k] = l0 + al * (l1 - l0);
      }
      for (int k = 0; k < n; ++k) {
        const float gr = 0.5f * (rv[k + 2] - rv[k]);
        const float gl = 0.5f * (lv[k + 2] - lv[k]);
        const float e = rv[k + 1] - af * lv[k + 1] - bf;
        const float j0 = 0.5f * (gr + af * gl), j1 = -lv[k + 1];
        q[0][k] += j0 * j0;
        q[1][k] += j0 * j1;
        q[2][k] -= j0;
        q[3][k] += j1 * j1;
        q[4][k] -= j1;
        q[5][k] += j0 * e;
        q[6][k] += j1 * e;
        q[7][k] -= e;
      }
    }
    double sum[8] = {};
    for (int m = 0; m < 8; ++m)
      for (int k = 0; k < n; ++k) sum[m] += static_cast<double>(q[m][k]);
    const double s00 = sum[0], s01 = sum[1], s02 = sum[2], s11 = sum[3], s12 = sum[4], g0 = sum[5], g1 = sum[6],
                 g2 = sum[7];
    Eigen::Matrix3d H;
    H << s00, s01, s02, s01, s11, s12, s02, s12, static_cast<double>(np);
    const Eigen::Vector3d delta = H.ldlt().solve(-Eigen::Vector3d(g0, g1, g2));
    if (!delta.allFinite()) return out;
    s += delta.x();
    a += delta.y();
    b += delta.z();
    if (std::abs(s) > 1.5) return out;
    if (std::abs(delta.x()) < 1e-3) {
      converged = true;
      break;
    }
  }
  if (!converged) return out;
  out.d = u - (xr0 + s) - off;
  out.ok = out.d > 0;
  return out;
}

}  // namespace

const std::vector<float>& DirectKeyframe::kernel(double sigma) {
  if (work_.kernel.empty() || work_.kernel_sigma != sigma) {
    work_.kernel = blurKernel(sigma);
    work_.kernel_sigma = sigma;
  }
  return work_.kernel;
}

template <class F>
void DirectKeyframe::forEachProjected(const SE3d& T_C_K, const DirectGeometry& g, int w, int h, F&& f) const {
  const Eigen::Matrix3d R = T_C_K.rotation();
  const Eigen::Vector3d t = T_C_K.translation();
  for (const Point& p : pts_) {
    const Eigen::Vector3d P = R * p.P + t;
    if (!(P.z() > 1e-6)) continue;
    const double u = g.fx * P.x() / P.z() + g.cx, v = g.fy * P.y() / P.z() + g.cy;
    if (!(u >= 0 && v >= 0 && u < w && v < h)) continue;
    f(u, v, g.fx * g.baseline / P.z());
  }
}

bool DirectKeyframe::priorFromPoints(const SE3d& T_C_K, const DirectGeometry& g, int w, int h, int tile) {
  const int tw = (w + tile - 1) / tile, th = (h + tile - 1) / tile;
  const std::size_t nt = static_cast<std::size_t>(tw) * static_cast<std::size_t>(th);
  work_.tile_lo.assign(nt, 1e30f);
  work_.tile_hi.assign(nt, -1e30f);
  bool any = false;
  forEachProjected(T_C_K, g, w, h, [&](double u, double v, double d) {
    const std::size_t k = static_cast<std::size_t>(static_cast<int>(v) / tile) * static_cast<std::size_t>(tw) +
                          static_cast<std::size_t>(static_cast<int>(u) / tile);
    work_.tile_lo[k] = std::min(work_.tile_lo[k], static_cast<float>(d));
    work_.tile_hi[k] = std::max(work_.tile_hi[k], static_cast<float>(d));
    any = true;
  });
  if (!any) return false;
  // Over each tile and its 8 neighbours; then the tiles with none take the range of the tiles
  // next to them, up to two tiles out (prior_far: twice the margin).
  const auto spread = [&](std::size_t k, int tx, int ty) {
    for (int ny = std::max(0, ty - 1); ny <= std::min(th - 1, ty + 1); ++ny)
      for (int nx = std::max(0, tx - 1); nx <= std::min(tw - 1, tx + 1); ++nx) {
        const std::size_t j = static_cast<std::size_t>(ny * tw + nx);
        work_.prior_lo[k] = std::min(work_.prior_lo[k], work_.tile_lo[j]);
        work_.prior_hi[k] = std::max(work_.prior_hi[k], work_.tile_hi[j]);
      }
  };
  work_.prior_lo.assign(nt, 1e30f);
  work_.prior_hi.assign(nt, -1e30f);
  work_.prior_far.assign(nt, 0);
  for (int ty = 0; ty < th; ++ty)
    for (int tx = 0; tx < tw; ++tx) spread(static_cast<std::size_t>(ty * tw + tx), tx, ty);
  for (int pass = 0; pass < 2; ++pass) {
    work_.tile_lo = work_.prior_lo;
    work_.tile_hi = work_.prior_hi;
    for (int ty = 0; ty < th; ++ty)
      for (int tx = 0; tx < tw; ++tx) {
        const std::size_t k = static_cast<std::size_t>(ty * tw + tx);
        if (work_.tile_hi[k] >= work_.tile_lo[k]) continue;
        spread(k, tx, ty);
        work_.prior_far[k] = 1;
      }
  }
  return true;
}

int DirectKeyframe::build(const ImageViewU8& left, const ImageViewU8& right, const DirectGeometry& g,
                          double d_lo, double d_hi, const DirectOptions& o, bool left_is_last_tracked,
                          const SE3d* T_C_K_prior) {
  const int W = left.width, H = left.height;
  // The disparity prior (priorFromPoints): per tile, the range of the current points'
  // disparities as seen from the new camera, spread over each tile and its neighbours.
  const int tile = o.prior_tile_px;
  const int tw = tile > 0 ? (W + tile - 1) / tile : 0;
  bool have_prior = T_C_K_prior && tile > 0 && priorFromPoints(*T_C_K_prior, g, W, H, tile);
  const auto margin_px = static_cast<float>(o.prior_margin_px);
  pts_.clear();
  g_ = g;
  const int h = o.stereo_window / 2;
  const int margin = h + 4;  // the refinement's reads around the left window too
  const double off = g.cx - g.cx1;
  const double min_g2 = o.min_gradient * o.min_gradient;
  blurStage(left, kernel(o.smooth_sigma), &work_.image);
  if (!left_is_last_tracked || (o.highpass_sigma > 0 && work_.small.empty())) lowStage(left, o.highpass_sigma, &work_.small);
  const cv::Mat& B = work_.image;
  const bool high = o.highpass_sigma > 0;
  // The band-passed keyframe image at a pixel: blurred minus the low-pass (lowAt).
  const auto band = [&](int x, int y) {
    return static_cast<double>(B.at<float>(y, x)) - (high ? lowAt(work_.small, x, y) : 0.0);
  };
  const int cell = o.cell_px;
  // Each cell's strongest gradient (3x3 Sobel of the blurred image; the low-pass's slow ramps
  // hardly change it): the squared magnitudes of a row of cells and their column-wise maxima
  // (vectorised, straight from the blurred rows), the cell's maximum from those, and only
  // where it is strong enough the first pixel (in raster order) that holds it.
  const auto cw = static_cast<std::size_t>(W);
  work_.mag2.assign(static_cast<std::size_t>(cell) * cw, 0.0f);
  work_.candidates.clear();
  work_.colmax.assign(cw, 0.0f);
  const int u_lo = margin, u_hi = W - margin;  // margin >= 1: the Sobel's reads stay inside
  for (int y0 = margin; y0 + cell <= H - margin; y0 += cell) {
    float* cm = work_.colmax.data();
    for (int r = 0; r < cell; ++r) {
      const float* p0 = B.ptr<float>(y0 + r - 1);
      const float* p1 = B.ptr<float>(y0 + r);
      const float* p2 = B.ptr<float>(y0 + r + 1);
      float* m2 = work_.mag2.data() + static_cast<std::size_t>(r) * cw;
      for (int u = u_lo; u < u_hi; ++u) {
        const float gx = 0.125f * ((p0[u + 1] - p0[u - 1]) + 2.0f * (p1[u + 1] - p1[u - 1]) + (p2[u + 1] - p2[u - 1]));
        const float gy = 0.125f * ((p2[u - 1] - p0[u - 1]) + 2.0f * (p2[u] - p0[u]) + (p2[u + 1] - p0[u + 1]));
        m2[u] = gx * gx + gy * gy;
      }
      if (r == 0)
        for (int u = u_lo; u < u_hi; ++u) cm[u] = m2[u];
      else
        for (int u = u_lo; u < u_hi; ++u) cm[u] = cm[u] < m2[u] ? m2[u] : cm[u];
    }
    for (int x0 = margin; x0 + cell <= W - margin; x0 += cell) {
      float best = cm[x0];
      for (int u = x0 + 1; u < x0 + cell; ++u) best = best < cm[u] ? cm[u] : best;
      if (!(best > static_cast<float>(min_g2))) continue;
      int bu = -1, bv = -1;
      for (int r = 0; r < cell && bu < 0; ++r) {
        const float* m2 = work_.mag2.data() + static_cast<std::size_t>(r) * cw;
        for (int u = x0; u < x0 + cell; ++u)
          if (m2[u] == best) {
            bu = u;
            bv = y0 + r;
            break;
          }
      }
      work_.candidates.push_back({bu, bv, ((y0 - margin) / cell) % 4 == 0 && ((x0 - margin) / cell) % 4 == 0});
    }
  }
  // Without a prior from the previous keyframe, one cell in 16 (every 4th in each direction)
  // is matched over the whole range first and gives the others their prior.
  const bool seed_pass = !have_prior && tile > 0;
  for (int pass = seed_pass ? 0 : 1; pass < 2; ++pass) {
    if (pass == 1 && seed_pass) have_prior = priorFromPoints(SE3d(), g, W, H, tile);
    for (const auto& cand : work_.candidates) {
      if (seed_pass && cand.seed != (pass == 0)) continue;
      const int bu = cand.u, bv = cand.v;
      StereoPoint sp;
      const std::size_t k =
          have_prior ? static_cast<std::size_t>((bv / tile) * tw + bu / tile) : std::size_t{0};
      if (have_prior && work_.prior_hi[k] >= work_.prior_lo[k]) {
        const float m = work_.prior_far[k] ? 2.0f * margin_px : margin_px;
        const double lo = std::max(d_lo, static_cast<double>(work_.prior_lo[k] - m));
        const double hi = std::min(d_hi, static_cast<double>(work_.prior_hi[k] + m));
        if (hi - lo >= 2.0) sp = matchPoint(left, right, bu, bv, off, lo, hi, o);
        if (hi - lo < 2.0 || (!sp.ok && sp.at_edge)) sp = matchPoint(left, right, bu, bv, off, d_lo, d_hi, o);
      } else {
        sp = matchPoint(left, right, bu, bv, off, d_lo, d_hi, o);
      }
      if (!sp.ok) continue;
      const double Z = g.fx * g.baseline / sp.d;
      Point p;
      p.P = Eigen::Vector3d(Z * (bu - g.cx) / g.fx, Z * (bv - g.cy) / g.fy, Z);
      // Its band-passed value and 3x3 Sobel gradient (grey / px).
      double nb[3][3];
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) nb[dy + 1][dx + 1] = band(bu + dx, bv + dy);
      p.intensity = nb[1][1];
      const double bgx = 0.125 * ((nb[0][2] - nb[0][0]) + 2.0 * (nb[1][2] - nb[1][0]) + (nb[2][2] - nb[2][0]));
      const double bgy = 0.125 * ((nb[2][0] - nb[0][0]) + 2.0 * (nb[2][1] - nb[0][1]) + (nb[2][2] - nb[0][2]));
      // d pi / d P and d P / d xi = [I, -[P]x] (exp(xi) P ~ P + rho + phi x P).
      const double X = p.P.x(), Y = p.P.y(), iz = 1.0 / Z;
      Eigen::Matrix<double, 2, 3> Jp;
      Jp << g.fx * iz, 0, -g.fx * X * iz * iz, 0, g.fy * iz, -g.fy * Y * iz * iz;
      Eigen::Matrix<double, 3, 6> Jx;
      Jx.leftCols<3>().setIdentity();
      Jx.rightCols<3>() << 0, Z, -Y, -Z, 0, X, Y, -X, 0;
      p.J = (Eigen::RowVector2d(bgx, bgy) * Jp * Jx).transpose();
      pts_.push_back(p);
    }
  }
  return size();
}

bool DirectKeyframe::disparityRange(const SE3d& T_C_K, const DirectGeometry& g, int w, int h, int min_points,
                                    double* lo, double* hi) const {
  double dlo = 1e300, dhi = -1e300;
  int n = 0;
  forEachProjected(T_C_K, g, w, h, [&](double, double, double d) {
    dlo = std::min(dlo, d);
    dhi = std::max(dhi, d);
    ++n;
  });
  if (n < min_points) return false;
  *lo = dlo;
  *hi = dhi;
  return true;
}

std::vector<Eigen::Vector3d> DirectKeyframe::points() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(pts_.size());
  for (const Point& p : pts_) out.push_back(p.P);
  return out;
}

DirectTrackResult DirectKeyframe::track(const ImageViewU8& current, const SE3d& T_C_K_init,
                                        const DirectOptions& o) {
  using Vec8 = Eigen::Matrix<double, 8, 1>;
  using Mat8 = Eigen::Matrix<double, 8, 8>;
  DirectTrackResult res;
  // The blurred current image only at the pixels the points need (a few thousand, each
  // computed once), its low-pass over the whole (reduced) image.
  lowStage(current, o.highpass_sigma, &work_.small);
  const std::vector<float>& gkernel = kernel(o.smooth_sigma);
  const float* gk = gkernel.data();
  const int gn = static_cast<int>(gkernel.size());
  // Each point's 2x2 blurred pixels of the current image, computed when the point first
  // lands in that pixel cell (points rarely change cells between iterations).
  work_.point_cell.assign(pts_.size(), -1);
  work_.point_blur.resize(pts_.size());
  const bool high = o.highpass_sigma > 0;
  SE3d T = T_C_K_init;
  double a = 1.0, b = 0.0;
  const int W = current.width, H = current.height;
  std::vector<double>& r = work_.residual;
  std::vector<char>& in = work_.in_view;
  std::vector<double>& absr = work_.abs_residual;
  r.resize(pts_.size());
  in.resize(pts_.size());
  absr.reserve(pts_.size());
  Mat8 H_last = Mat8::Identity();  // the last iteration's Hessian (its inverse: the covariance)
  int it = 0;
  for (; it < o.iterations; ++it) {
    const Eigen::Matrix3d R = T.rotation();
    const Eigen::Vector3d t = T.translation();
    absr.clear();
    for (std::size_t i = 0; i < pts_.size(); ++i) {
      const Eigen::Vector3d Pc = R * pts_[i].P + t;
      in[i] = 0;
      if (!(Pc.z() > 1e-6)) continue;
      const double u = g_.fx * Pc.x() / Pc.z() + g_.cx, v = g_.fy * Pc.y() / Pc.z() + g_.cy;
      if (!(u >= 0.0 && v >= 0.0 && u < W - 1.0 && v < H - 1.0)) continue;
      const int x0 = static_cast<int>(u), y0 = static_cast<int>(v);
      const double ax = u - x0, ay = v - y0;
      std::array<float, 4>& bq = work_.point_blur[i];
      const int cell = y0 * W + x0;
      if (work_.point_cell[i] != cell) {
        work_.point_cell[i] = cell;
        blurredQuad(current, gk, gn, x0, y0, &bq);
      }
      const double b00 = bq[0], b10 = bq[1], b01 = bq[2], b11 = bq[3];
      const double top = b00 + ax * (b10 - b00), bot = b01 + ax * (b11 - b01);
      r[i] = top + ay * (bot - top) - (high ? lowAt(work_.small, u, v) : 0.0) - a * pts_[i].intensity - b;
      in[i] = 1;
      absr.push_back(std::abs(r[i]));
    }
    res.points_in_view = static_cast<int>(absr.size());
    if (res.points_in_view < o.min_points) return res;
    // (absr is not needed after its median: ordered in place.)
    const std::size_t mid = absr.size() / 2;
    std::nth_element(absr.begin(), absr.begin() + static_cast<std::ptrdiff_t>(mid), absr.end());
    const double sigma = std::max(0.5, 1.4826 * absr[mid]);
    const bool tukey = it >= 3;
    const double c = tukey ? o.tukey_sigma * sigma : 1.345 * sigma;
    // Normal equations: the weighted Jacobian rows sqrt(w) J (N x 8) and residuals sqrt(w) e,
    // then H = A^T A and g = A^T e in one matrix product each (vectorised, blocked).
    Eigen::Matrix<double, Eigen::Dynamic, 8>& A = work_.A;
    Eigen::VectorXd& we = work_.we;
    if (A.rows() < static_cast<Eigen::Index>(pts_.size())) {
      A.resize(static_cast<Eigen::Index>(pts_.size()), 8);
      we.resize(static_cast<Eigen::Index>(pts_.size()));
    }
    double wsum = 0, wr2 = 0;
    int inliers = 0;
    for (std::size_t i = 0; i < pts_.size(); ++i) {
      if (!in[i]) continue;
      const double e = r[i], ae = std::abs(e);
      double w;
      if (tukey) {
        if (ae >= c) continue;
        const double q = 1.0 - (e / c) * (e / c);
        w = q * q;
      } else {
        w = ae <= c ? 1.0 : c / ae;
      }
      const double sw = std::sqrt(w), swa = sw * a;
      const Eigen::Matrix<double, 6, 1>& Jp = pts_[i].J;
      for (int k = 0; k < 6; ++k) A(inliers, k) = swa * Jp(k);
      A(inliers, 6) = sw * pts_[i].intensity;
      A(inliers, 7) = sw;
      we(inliers) = sw * e;
      ++inliers;
      wsum += w;
      wr2 += w * e * e;
    }
    const Mat8 Hs = A.topRows(inliers).transpose() * A.topRows(inliers);
    const Vec8 gs = A.topRows(inliers).transpose() * we.head(inliers);
    res.inliers = inliers;
    res.rms_grey = wsum > 0 ? std::sqrt(wr2 / wsum) : 0.0;
    if (inliers < o.min_points) return res;
    H_last = Hs;
    const Vec8 delta = H_last.ldlt().solve(gs);
    if (!delta.allFinite()) return res;
    const Eigen::Matrix<double, 6, 1> xi = delta.head<6>();
    T = T * SE3d::exp(xi).inverse();
    a += delta(6);
    b += delta(7);
    if (tukey && xi.head<3>().norm() < 1e-6 && xi.tail<3>().norm() < 1e-6) {  // converged
      ++it;
      break;
    }
  }
  // Every exit above returns not ok; here the loop converged or used all its iterations
  // (accepted too: the last steps are then tiny, not a divergence, on the sequences seen).
  res.iterations = it;
  res.T_C_K = T;
  res.gain = a;
  res.bias = b;
  // Covariance of the twist: the weighted residual variance times the inverse Hessian (the
  // points taken as independent, so optimistic).
  res.cov_xi = (res.rms_grey * res.rms_grey) * H_last.ldlt().solve(Mat8::Identity()).topLeftCorner<6, 6>();
  res.ok = res.points_in_view >= o.min_points && res.inliers >= o.min_inlier_fraction * res.points_in_view &&
           a > 0.5 && a < 2.0;
  return res;
}

}  // namespace agrivo::stereo_detail
