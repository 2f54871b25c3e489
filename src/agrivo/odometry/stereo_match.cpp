#include "agrivo/odometry/stereo_match.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace agrivo::stereo_detail {

bool cutTemplate(const ImageViewU8& image, int x, int y, int n, Template* tpl) {
  if (n < 3 || x < 0 || y < 0 || x + n > image.width || y + n > image.height) return false;
  tpl->x = x;
  tpl->y = y;
  tpl->n = n;
  tpl->t.resize(static_cast<std::size_t>(n) * n);
  std::int64_t s = 0, ss = 0;
  for (int r = 0; r < n; ++r) {
    const std::uint8_t* row = image.row(y + r) + x;
    std::uint8_t* dst = tpl->t.data() + static_cast<std::size_t>(r) * n;
    for (int c = 0; c < n; ++c) {
      dst[c] = row[c];
      s += row[c];
      ss += row[c] * row[c];
    }
  }
  const double count = static_cast<double>(n) * n;
  tpl->mean = static_cast<double>(s) / count;
  tpl->stddev = std::sqrt(std::max(0.0, static_cast<double>(ss) / count - tpl->mean * tpl->mean));
  return true;
}

bool nccSurface(const Template& tpl, const ImageViewU8& img, int x0, int y0, int w, int h,
                NccSurface* out) {
  const int n = tpl.n;
  int xa = std::max(x0, 0), ya = std::max(y0, 0);
  int xb = std::min(x0 + w, img.width - n + 1), yb = std::min(y0 + h, img.height - n + 1);
  if (xb <= xa || yb <= ya) return false;
  out->x0 = xa;
  out->y0 = ya;
  out->w = xb - xa;
  out->h = yb - ya;
  out->v.assign(static_cast<std::size_t>(out->w) * out->h, -2.0);
  const double count = static_cast<double>(n) * n;
  const double t_norm = tpl.stddev * count;
  if (!(tpl.stddev > 1e-9)) return true;
  // Window sums of I and I^2 from integral images over the searched region; only the
  // correlation sum T . I is computed per position (below).
  const int rw = out->w + n - 1, rh = out->h + n - 1;
  thread_local std::vector<std::int64_t> s1, s2;
  s1.assign(static_cast<std::size_t>(rw + 1) * (rh + 1), 0);
  s2.assign(static_cast<std::size_t>(rw + 1) * (rh + 1), 0);
  for (int y = 0; y < rh; ++y) {
    const std::uint8_t* row = img.row(ya + y) + xa;
    std::int64_t a1 = 0, a2 = 0;
    for (int x = 0; x < rw; ++x) {
      a1 += row[x];
      a2 += row[x] * row[x];
      const std::size_t k = static_cast<std::size_t>(y + 1) * (rw + 1) + (x + 1);
      s1[k] = s1[k - static_cast<std::size_t>(rw + 1)] + a1;
      s2[k] = s2[k - static_cast<std::size_t>(rw + 1)] + a2;
    }
  }
  auto box = [&](const std::vector<std::int64_t>& S, int x, int y) {
    const std::size_t W = static_cast<std::size_t>(rw + 1);
    return S[(y + n) * W + (x + n)] - S[y * W + (x + n)] - S[(y + n) * W + x] + S[y * W + x];
  };
  // The correlation sums T . I of every position (sums, row-major), by whichever method is
  // fastest for the shape (measured on x86-64 SSE2), then one normalisation for all:
  // - for a square-ish search area (a temporal search of +-8 px or more) with a template of
  //   16 px or more, OpenCV's cross-correlation (cv::matchTemplate, TM_CCORR: by the DFT for
  //   such sizes), 2-3x faster than either loop below there; its sums are in floating point
  //   (float rounding, far below what moves a peak);
  // - exact integer loops otherwise, in one of two orders:
  //   - by position: a dot product per template row (int16 lanes, multiply-add pairs), best
  //     when a template row is a multiple of 16 pixels or nearly, or when there are few
  //     positions (the seed's 51 px stereo rows, the left-right check's 7 positions);
  //   - by template pixel: its value times a contiguous run of the image row, added to one
  //     accumulator per position, best for short or odd template rows over many positions
  //     (31 px windows over a disparity range: 2.2x; 15 px coarse windows: 5.6x).
  const std::size_t nw = static_cast<std::size_t>(out->w);
  thread_local std::vector<double> sums;
  sums.resize(nw * static_cast<std::size_t>(out->h));
  if (n >= 16 && out->w >= 16 && out->h >= 16) {
    const cv::Mat I(rh, rw, CV_8UC1, const_cast<std::uint8_t*>(img.row(ya) + xa),
                    static_cast<std::size_t>(img.stride_bytes));
    const cv::Mat T(n, n, CV_8UC1, const_cast<std::uint8_t*>(tpl.t.data()));
    thread_local cv::Mat cc;
    cv::matchTemplate(I, T, cc, cv::TM_CCORR);
    for (int y = 0; y < out->h; ++y) {
      const float* crow = cc.ptr<float>(y);
      double* srow = sums.data() + static_cast<std::size_t>(y) * nw;
      for (std::size_t i = 0; i < nw; ++i) srow[i] = static_cast<double>(crow[i]);
    }
  } else {
    const bool narrow = count * 255.0 * 255.0 < 2147483647.0;  // int32 cannot overflow
    const bool by_position = !narrow || out->w < 16 || (n >= 32 && n % 16 <= 4);
    thread_local std::vector<std::int32_t> acc32;
    thread_local std::vector<std::int16_t> t16;
    if (by_position) {
      t16.resize(tpl.t.size());
      for (std::size_t k = 0; k < tpl.t.size(); ++k) t16[k] = static_cast<std::int16_t>(tpl.t[k]);
    }
    for (int py = ya; py < yb; ++py) {
      double* srow = sums.data() + static_cast<std::size_t>(py - ya) * nw;
      if (by_position) {
        for (int px = xa; px < xb; ++px) {
          std::int64_t sti = 0;
          for (int r = 0; r < n; ++r) {
            const std::uint8_t* ip = img.row(py + r) + px;
            const std::int16_t* tp = t16.data() + static_cast<std::size_t>(r) * n;
            std::int32_t acc = 0;  // one row: at most 201 * 255 * 255
            for (int k = 0; k < n; ++k) acc += static_cast<std::int32_t>(tp[k]) * static_cast<std::int16_t>(ip[k]);
            sti += acc;
          }
          srow[px - xa] = static_cast<double>(sti);
        }
      } else {
        acc32.assign(nw, 0);
        std::int32_t* a = acc32.data();
        for (int r = 0; r < n; ++r) {
          const std::uint8_t* ip = img.row(py + r) + xa;
          const std::uint8_t* tp = tpl.t.data() + static_cast<std::size_t>(r) * n;
          for (int k = 0; k < n; ++k) {
            const std::int32_t tk = tp[k];
            const std::uint8_t* src = ip + k;
            for (std::size_t i = 0; i < nw; ++i) a[i] += tk * static_cast<std::int32_t>(src[i]);
          }
        }
        for (std::size_t i = 0; i < nw; ++i) srow[i] = static_cast<double>(a[i]);
      }
    }
  }
  for (int y = 0; y < out->h; ++y) {
    for (int x = 0; x < out->w; ++x) {
      const double si = static_cast<double>(box(s1, x, y));
      const double sii = static_cast<double>(box(s2, x, y));
      const double mi = si / count;
      const double var_i = sii / count - mi * mi;
      if (var_i <= 1e-9) continue;
      const std::size_t k = static_cast<std::size_t>(y) * nw + static_cast<std::size_t>(x);
      const double num = sums[k] - count * tpl.mean * mi;
      out->v[k] = std::clamp(num / (t_norm * std::sqrt(var_i)), -1.0, 1.0);
    }
  }
  return true;
}

IntPeak selectPeak(const NccSurface& s, const Eigen::Vector2d& expected, const GateOptions& gate) {
  IntPeak p;
  double best = -2.0;
  int bi = -1, bj = -1;
  for (int j = 0; j < s.h; ++j)
    for (int i = 0; i < s.w; ++i)
      if (s.at(i, j) > best) {
        best = s.at(i, j);
        bi = i;
        bj = j;
      }
  if (bi < 0 || best <= -1.5) return p;
  // Interior local maxima (>= their 8 neighbours).
  struct Cand {
    int i, j;
    double v;
  };
  std::vector<Cand> maxima;
  for (int j = 1; j + 1 < s.h; ++j)
    for (int i = 1; i + 1 < s.w; ++i) {
      const double v = s.at(i, j);
      if (v <= -1.5) continue;
      bool is_max = true;
      for (int dj = -1; dj <= 1 && is_max; ++dj)
        for (int di = -1; di <= 1; ++di)
          if ((di || dj) && s.at(i + di, j + dj) > v) {
            is_max = false;
            break;
          }
      if (is_max) maxima.push_back({i, j, v});
    }
  p.valid = true;
  if (maxima.empty()) {  // no clear peak: the highest value
    p.i = bi;
    p.j = bj;
    p.value = best;
  } else {
    double top = -2.0;
    for (const Cand& c : maxima) top = std::max(top, c.v);
    double best_score = -1e300;
    int chosen = -1;
    for (std::size_t k = 0; k < maxima.size(); ++k) {
      const Cand& c = maxima[k];
      if (c.v < top - gate.range) continue;
      ++p.candidates;
      const double dist = std::hypot(c.i - expected.x(), c.j - expected.y());
      const double score = c.v - gate.distance_weight * dist;
      if (score > best_score) {
        best_score = score;
        chosen = static_cast<int>(k);
      }
    }
    p.i = maxima[static_cast<std::size_t>(chosen)].i;
    p.j = maxima[static_cast<std::size_t>(chosen)].j;
    p.value = maxima[static_cast<std::size_t>(chosen)].v;
    for (std::size_t k = 0; k < maxima.size(); ++k) {
      if (static_cast<int>(k) == chosen) continue;
      const Cand& c = maxima[k];
      if (std::abs(c.i - p.i) <= 1 && std::abs(c.j - p.j) <= 1) continue;  // same plateau
      p.second = std::max(p.second, static_cast<double>(c.v));
    }
  }
  p.at_border = p.i == 0 || p.j == 0 || p.i == s.w - 1 || p.j == s.h - 1;
  return p;
}

bool paraboloidPeak(const NccSurface& s, int i, int j, Eigen::Vector2d* offset,
                    Eigen::Matrix2d* curvature, double* value) {
  offset->setZero();
  curvature->setZero();
  *value = (i >= 0 && j >= 0 && i < s.w && j < s.h) ? s.at(i, j) : -2.0;
  if (i < 1 || j < 1 || i + 1 >= s.w || j + 1 >= s.h) return false;
  // Least squares over the 3x3 cells (x, y in {-1, 0, 1}): b, c, e decouple; a, d, f solve
  // [9 6 6; 6 6 4; 6 4 6] (a d f)^T = (sum z, sum x^2 z, sum y^2 z).
  double sz = 0, sxz = 0, syz = 0, sxyz = 0, sx2z = 0, sy2z = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const double z = s.at(i + dx, j + dy);
      if (z <= -1.5) return false;
      sz += z;
      sxz += dx * z;
      syz += dy * z;
      sxyz += dx * dy * z;
      sx2z += dx * dx * z;
      sy2z += dy * dy * z;
    }
  const double b = sxz / 6.0, c = syz / 6.0, e = sxyz / 4.0;
  Eigen::Matrix3d N;
  N << 9, 6, 6, 6, 6, 4, 6, 4, 6;
  const Eigen::Vector3d adf = N.inverse() * Eigen::Vector3d(sz, sx2z, sy2z);
  const double a = adf(0), d = adf(1), f = adf(2);
  Eigen::Matrix2d H;
  H << 2 * d, e, e, 2 * f;
  const Eigen::Matrix2d A = -H;
  if (!(A(0, 0) > 0 && A.determinant() > 0)) return false;
  Eigen::Vector2d o = A.inverse() * Eigen::Vector2d(b, c);  // grad = (b, c) + H o = 0
  o = o.cwiseMax(-1.0).cwiseMin(1.0);
  *offset = o;
  *curvature = A;
  *value = a + b * o.x() + c * o.y() + d * o.x() * o.x() + e * o.x() * o.y() + f * o.y() * o.y();
  return true;
}

bool refineTranslation(const Template& tpl, const ImageViewU8& img, Eigen::Vector2d* pos,
                       int iterations) {
  const int n = tpl.n;
  if (iterations <= 0 || n < 5) return false;
  // Template pixels 1..n-2 (central differences inside the template).
  const int m = n - 2;
  const std::size_t count = static_cast<std::size_t>(m) * m;
  std::vector<double> tv(count), gx(count), gy(count), iv(count);
  double mean = 0.0;
  for (int y = 1; y <= m; ++y)
    for (int x = 1; x <= m; ++x) mean += tpl.t[static_cast<std::size_t>(y) * n + x];
  mean /= static_cast<double>(count);
  double var = 0.0;
  for (int y = 1; y <= m; ++y)
    for (int x = 1; x <= m; ++x) {
      const double d = tpl.t[static_cast<std::size_t>(y) * n + x] - mean;
      var += d * d;
    }
  const double sd = std::sqrt(var / static_cast<double>(count));
  if (!(sd > 1e-6)) return false;
  Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
  std::size_t k = 0;
  for (int y = 1; y <= m; ++y)
    for (int x = 1; x <= m; ++x, ++k) {
      const std::uint8_t* r = tpl.t.data() + static_cast<std::size_t>(y) * n;
      tv[k] = static_cast<double>((r[x] - mean) / sd);
      gx[k] = static_cast<double>(0.5 * (r[x + 1] - r[x - 1]) / sd);
      gy[k] = static_cast<double>(0.5 * (static_cast<double>(r[x + n]) - r[x - n]) / sd);
      H(0, 0) += static_cast<double>(gx[k]) * gx[k];
      H(0, 1) += static_cast<double>(gx[k]) * gy[k];
      H(1, 1) += static_cast<double>(gy[k]) * gy[k];
    }
  H(1, 0) = H(0, 1);
  if (!(H.determinant() > 1e-9 * H.trace() * H.trace())) return false;
  const Eigen::Matrix2d Hinv = H.inverse();
  Eigen::Vector2d p = *pos;
  const Eigen::Vector2d start = p;
  for (int it = 0; it < iterations; ++it) {
    const double ox = p.x() + 1.0, oy = p.y() + 1.0;  // image position of template pixel (1,1)
    const int ix = static_cast<int>(std::floor(ox)), iy = static_cast<int>(std::floor(oy));
    if (ix < 0 || iy < 0 || ix + m >= img.width || iy + m >= img.height) return false;
    const double fx = static_cast<double>(ox - ix), fy = static_cast<double>(oy - iy);
    const double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy,
                w11 = fx * fy;
    double s = 0.0, ss = 0.0;
    k = 0;
    for (int y = 0; y < m; ++y) {
      const std::uint8_t* r0 = img.row(iy + y) + ix;
      const std::uint8_t* r1 = img.row(iy + y + 1) + ix;
      for (int x = 0; x < m; ++x, ++k) {
        const double v = w00 * r0[x] + w10 * r0[x + 1] + w01 * r1[x] + w11 * r1[x + 1];
        iv[k] = v;
        s += static_cast<double>(v);
        ss += static_cast<double>(v) * v;
      }
    }
    const double im = s / static_cast<double>(count);
    const double isd = std::sqrt(std::max(0.0, ss / static_cast<double>(count) - im * im));
    if (!(isd > 1e-6)) return false;
    const double a = static_cast<double>(1.0 / isd), b0 = static_cast<double>(-im / isd);
    double bx = 0.0, by = 0.0;
    for (std::size_t q = 0; q < count; ++q) {
      const double e = (iv[q] * a + b0) - tv[q];
      bx += static_cast<double>(gx[q] * e);
      by += static_cast<double>(gy[q] * e);
    }
    const Eigen::Vector2d delta = Hinv * Eigen::Vector2d(bx, by);
    p -= delta;
    if ((p - start).norm() > 2.0 || !p.allFinite()) return false;
    if (delta.norm() < 1e-3) break;
  }
  *pos = p;
  return true;
}

}  // namespace agrivo::stereo_detail
