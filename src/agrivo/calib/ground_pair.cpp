// Camera height and tilt from one image pair with known motion; planar motion of a pair
// (ground_pair.h).

#include "agrivo/calib/ground_pair.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "agrivo/calib/ground.h"
#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"

namespace agrivo::calib {

bool GroundPairOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(min_range_m >= 0.0) || !std::isfinite(min_range_m)) return bad("min_range_m must be >= 0");
  if (!(max_range_m > min_range_m) || !std::isfinite(max_range_m)) return bad("max_range_m must exceed min_range_m");
  if (!(half_width_m > 0.0) || !std::isfinite(half_width_m)) return bad("half_width_m must be positive");
  if (pyramid_levels < 1 || pyramid_levels > 8) return bad("pyramid_levels must be in [1, 8]");
  if (iterations < 1 || iterations > 200) return bad("iterations must be in [1, 200]");
  if (!(min_gradient >= 0.0) || !std::isfinite(min_gradient)) return bad("min_gradient must be >= 0");
  if (full_resolution_step < 1 || full_resolution_step > 8) return bad("full_resolution_step must be in [1, 8]");
  if (!(attitude_prior_rad > 0.0) || !std::isfinite(attitude_prior_rad))
    return bad("attitude_prior_rad must be positive");
  if (!(scan_forward_max_m >= scan_forward_min_m) || !std::isfinite(scan_forward_min_m) ||
      !std::isfinite(scan_forward_max_m))
    return bad("scan_forward_max_m must be >= scan_forward_min_m");
  if (!(scan_forward_step_m > 0.0) || (scan_forward_max_m - scan_forward_min_m) / scan_forward_step_m > 10000.0)
    return bad("scan_forward_step_m must be positive (at most 10000 steps)");
  return true;
}

SE2d planarMotionFromCamera(const SE3d& T_BS, const SE3d& T_c0_c1) {
  return SE2d::fromSE3(T_BS * T_c0_c1 * T_BS.inverse());
}

namespace {

using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

/// One pyramid level: both images and image 1's gradients (float, grey levels).
struct Level {
  cv::Mat i0, i1, gx1, gy1, gmag0;
  double scale = 1.0;  ///< level pixel = full-resolution pixel * scale (pixel centres: pyrDown)
};

cv::Mat wrap(const ImageViewU8& v) {
  return cv::Mat(v.height, v.width, CV_8U, const_cast<std::uint8_t*>(v.data), static_cast<std::size_t>(v.stride_bytes));
}

std::vector<Level> buildLevels(const ImageViewU8& a, const ImageViewU8& b, int levels) {
  std::vector<Level> out(static_cast<std::size_t>(levels));
  wrap(a).convertTo(out[0].i0, CV_32F);
  wrap(b).convertTo(out[0].i1, CV_32F);
  for (int l = 0; l < levels; ++l) {
    Level& L = out[static_cast<std::size_t>(l)];
    if (l > 0) {
      const Level& P = out[static_cast<std::size_t>(l - 1)];
      cv::pyrDown(P.i0, L.i0);
      cv::pyrDown(P.i1, L.i1);
      L.scale = 0.5 * P.scale;
    }
    // Central differences (Sobel with a 1-tap smoothing kernel: [-1 0 1] / 2).
    cv::Sobel(L.i1, L.gx1, CV_32F, 1, 0, 1, 0.5);
    cv::Sobel(L.i1, L.gy1, CV_32F, 0, 1, 1, 0.5);
    cv::Mat gx0, gy0;
    cv::Sobel(L.i0, gx0, CV_32F, 1, 0, 1, 0.5);
    cv::Sobel(L.i0, gy0, CV_32F, 0, 1, 1, 0.5);
    cv::magnitude(gx0, gy0, L.gmag0);
  }
  return out;
}

/// Bilinear sample; the caller keeps 0 <= x < cols - 1, 0 <= y < rows - 1.
inline double bilinear(const cv::Mat& m, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const float* r0 = m.ptr<float>(y0) + x0;
  const float* r1 = m.ptr<float>(y0 + 1) + x0;
  const double top = static_cast<double>(r0[0]) + fx * static_cast<double>(r0[1] - r0[0]);
  const double bot = static_cast<double>(r1[0]) + fx * static_cast<double>(r1[1] - r1[0]);
  return top + fy * (bot - top);
}

struct Sample {
  Eigen::Vector3d ray;  ///< undistorted unit ray of the image-0 pixel (camera 0)
  double v0 = 0.0;      ///< image-0 grey level at this level
};

/// Image-1 pixels (full resolution) of every sample for parameters p; ok[k] = 0 where the
/// warp fails (behind the camera, ray above the horizon).
using WarpFn = std::function<void(const VecX& p, const std::vector<Sample>& s, std::vector<Eigen::Vector2d>* uv,
                                  std::vector<char>* ok)>;

/// The samples of one level: textured image-0 pixels whose ground point (with T_BS_window)
/// lies in the road window.
std::vector<Sample> makeSamples(const Camera& cam, const SE3d& T_BS_window, const Level& L, int step,
                                const GroundPairOptions& o, double x_near) {
  std::vector<Sample> s;
  const int margin = 2;
  const double x_lo = std::max(o.min_range_m, x_near);
  for (int v = margin; v < L.i0.rows - margin; v += step) {
    for (int u = margin; u < L.i0.cols - margin; u += step) {
      if (static_cast<double>(L.gmag0.at<float>(v, u)) < o.min_gradient) continue;
      const Eigen::Vector2d uv(u / L.scale, v / L.scale);
      const auto g = pixelToGround(cam, T_BS_window, uv);
      if (!g || g->x() < x_lo || g->x() > o.max_range_m || std::abs(g->y()) > o.half_width_m) continue;
      Eigen::Vector3d ray;
      if (!cam.unproject(uv, &ray)) continue;
      s.push_back({ray, static_cast<double>(L.i0.at<float>(v, u))});
    }
  }
  return s;
}

struct Eval {
  std::vector<double> e;    ///< residuals (valid samples)
  std::vector<int> idx;     ///< sample index of each residual
  std::vector<Eigen::Vector2d> grad;  ///< image-1 gradient at the warped point (level px)
  std::vector<Eigen::Vector2d> uv;    ///< warped point (level px), per residual
  double gain = 1.0, bias = 0.0;
};

/// Warps the samples with p and evaluates the residuals. Gain and bias are estimated (weighted
/// least squares with weights w, indexed by sample; empty: all 1) unless fixed_gain and
/// fixed_bias are given.
Eval evaluate(const Level& L, const std::vector<Sample>& s, const WarpFn& warp, const VecX& p,
              const std::vector<double>& w, const double* fixed_gain, const double* fixed_bias) {
  std::vector<Eigen::Vector2d> uv;
  std::vector<char> ok;
  warp(p, s, &uv, &ok);
  Eval ev;
  std::vector<double> val;
  const double xmax = L.i1.cols - 1.001, ymax = L.i1.rows - 1.001;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (!ok[k]) continue;
    const double x = uv[k].x() * L.scale, y = uv[k].y() * L.scale;
    if (!(x >= 0.0 && y >= 0.0 && x < xmax && y < ymax)) continue;
    ev.idx.push_back(static_cast<int>(k));
    val.push_back(bilinear(L.i1, x, y));
    ev.grad.emplace_back(bilinear(L.gx1, x, y), bilinear(L.gy1, x, y));
    ev.uv.emplace_back(x, y);
  }
  if (fixed_gain && fixed_bias) {
    ev.gain = *fixed_gain;
    ev.bias = *fixed_bias;
  } else {
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < val.size(); ++i) {
      const double wi = w.empty() ? 1.0 : w[static_cast<std::size_t>(ev.idx[i])];
      const double x = s[static_cast<std::size_t>(ev.idx[i])].v0, y = val[i];
      sw += wi;
      sx += wi * x;
      sy += wi * y;
      sxx += wi * x * x;
      sxy += wi * x * y;
    }
    const double det = sw * sxx - sx * sx;
    if (sw > 0.0 && det > 1e-9 * sw * sw) {
      ev.gain = (sw * sxy - sx * sy) / det;
      ev.bias = (sy - ev.gain * sx) / sw;
    } else if (sw > 0.0) {
      ev.gain = 1.0;
      ev.bias = (sy - sx) / sw;
    }
  }
  ev.e.resize(val.size());
  for (std::size_t i = 0; i < val.size(); ++i)
    ev.e[i] = val[i] - (ev.gain * s[static_cast<std::size_t>(ev.idx[i])].v0 + ev.bias);
  return ev;
}

double medianAbs(const std::vector<double>& e) {
  if (e.empty()) return 0.0;
  std::vector<double> a(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) a[i] = std::abs(e[i]);
  auto mid = a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2);
  std::nth_element(a.begin(), mid, a.end());
  return *mid;
}

/// Robust (Huber) cost of the samples valid in both evaluations (a sample that leaves image 1
/// under one of the parameter sets is left out of the comparison: counting it as an outlier
/// would favour parameters that move the image less).
double huberCost(const Eval& ev, const Eval& other, std::size_t n_samples, double c) {
  std::vector<char> in_other(n_samples, 0);
  for (int k : other.idx) in_other[static_cast<std::size_t>(k)] = 1;
  double sum = 0.0;
  for (std::size_t i = 0; i < ev.e.size(); ++i) {
    if (!in_other[static_cast<std::size_t>(ev.idx[i])]) continue;
    const double a = std::abs(ev.e[i]);
    sum += a <= c ? 0.5 * a * a : c * a - 0.5 * c * c;
  }
  return sum;
}

struct Prior {
  VecX weight;  ///< inverse variance per parameter (0: none)
  VecX centre;
};

struct LevelResult {
  VecX p;
  MatX H;  ///< Gauss-Newton matrix of the last iteration (without damping)
  double sigma = 0.0, rms_in = 0.0, gain = 1.0, bias = 0.0;
  int n = 0, n_in = 0, iterations = 0;
  bool converged = false;
};

LevelResult alignLevel(const Level& L, const std::vector<Sample>& s, const WarpFn& warp, const VecX& p0,
                       const VecX& eps, const VecX& tol, const Prior& prior, int max_iterations) {
  const int np = static_cast<int>(p0.size());
  LevelResult r;
  r.p = p0;
  r.H = MatX::Identity(np, np);
  std::vector<double> w;  // per sample weight from the previous iteration
  double lambda = 1e-3;
  for (int it = 0; it < max_iterations; ++it) {
    ++r.iterations;
    const Eval ev = evaluate(L, s, warp, r.p, w, nullptr, nullptr);
    if (ev.e.size() < 50) break;
    const double sigma = std::max(0.5, 1.4826 * medianAbs(ev.e));
    const double c = 1.345 * sigma;
    // Jacobian by finite differences of the warp (chain rule through image 1's gradient).
    std::vector<std::vector<Eigen::Vector2d>> duv(static_cast<std::size_t>(np));
    std::vector<std::vector<char>> dok(static_cast<std::size_t>(np));
    for (int j = 0; j < np; ++j) {
      VecX q = r.p;
      q(j) += eps(j);
      warp(q, s, &duv[static_cast<std::size_t>(j)], &dok[static_cast<std::size_t>(j)]);
    }
    MatX H = MatX::Zero(np, np);
    VecX g = VecX::Zero(np);
    w.assign(s.size(), 0.0);
    double sse_in = 0.0;
    int n_in = 0;
    Eigen::VectorXd J(np);
    for (std::size_t i = 0; i < ev.e.size(); ++i) {
      const std::size_t k = static_cast<std::size_t>(ev.idx[i]);
      bool good = true;
      for (int j = 0; j < np; ++j) {
        if (!dok[static_cast<std::size_t>(j)][k]) {
          good = false;
          break;
        }
        const Eigen::Vector2d d = (duv[static_cast<std::size_t>(j)][k] * L.scale - ev.uv[i]) / eps(j);
        J(j) = ev.grad[i].dot(d);
      }
      if (!good) continue;
      const double a = std::abs(ev.e[i]);
      const double wi = a <= c ? 1.0 : c / a;
      w[k] = wi;
      H += wi * J * J.transpose();
      g += wi * J * ev.e[i];
      if (a <= c) {
        sse_in += ev.e[i] * ev.e[i];
        ++n_in;
      }
    }
    // Prior terms.
    for (int j = 0; j < np; ++j) {
      if (prior.weight.size() == np && prior.weight(j) > 0.0) {
        const double pw = prior.weight(j) * sigma * sigma;  // prior in units of the data term
        H(j, j) += pw;
        g(j) += pw * (r.p(j) - prior.centre(j));
      }
    }
    r.H = H;
    r.sigma = sigma;
    r.n = static_cast<int>(ev.e.size());
    r.n_in = n_in;
    r.rms_in = n_in > 0 ? std::sqrt(sse_in / n_in) : 0.0;
    r.gain = ev.gain;
    r.bias = ev.bias;
    auto priorCost = [&](const VecX& p) {
      double pc = 0.0;
      if (prior.weight.size() == np)
        for (int j = 0; j < np; ++j)
          pc += 0.5 * prior.weight(j) * sigma * sigma * (p(j) - prior.centre(j)) * (p(j) - prior.centre(j));
      return pc;
    };
    // Levenberg step, damping raised until the robust cost falls.
    bool accepted = false;
    VecX dp;
    for (int tries = 0; tries < 8; ++tries) {
      MatX A = H;
      for (int j = 0; j < np; ++j) A(j, j) += lambda * std::max(H(j, j), 1e-12);
      dp = A.ldlt().solve(-g);
      if (!dp.allFinite()) break;
      const VecX q = r.p + dp;
      const Eval e2 = evaluate(L, s, warp, q, {}, &ev.gain, &ev.bias);
      if (huberCost(e2, ev, s.size(), c) + priorCost(q) < huberCost(ev, e2, s.size(), c) + priorCost(r.p)) {
        r.p = q;
        lambda = std::max(1e-7, lambda * 0.1);
        accepted = true;
        break;
      }
      lambda *= 10.0;
    }
    if (!accepted) {
      r.converged = true;  // no descent: at the minimum of this level
      break;
    }
    bool small = true;
    for (int j = 0; j < np; ++j)
      if (std::abs(dp(j)) > tol(j)) small = false;
    if (small) {
      r.converged = true;
      break;
    }
  }
  return r;
}

/// Runs alignLevel from the coarsest level to the finest.
struct PyramidResult {
  LevelResult fine;
  int samples_fine = 0;
  int iterations = 0;
};

PyramidResult alignPyramid(const Camera& cam, const SE3d& T_BS_window, const std::vector<Level>& levels,
                           const GroundPairOptions& o, const WarpFn& warp, VecX p, const VecX& eps, const VecX& tol,
                           const Prior& prior, double x_near,
                           const std::function<VecX(const Level&, const std::vector<Sample>&)>& start_at_top) {
  PyramidResult out;
  bool started = false;
  for (int l = static_cast<int>(levels.size()) - 1; l >= 0; --l) {
    const Level& L = levels[static_cast<std::size_t>(l)];
    const std::vector<Sample> s = makeSamples(cam, T_BS_window, L, l == 0 ? o.full_resolution_step : 1, o, x_near);
    // A level with few samples (the coarsest ones over a small window) is skipped: its
    // minimum can lie far from the true one.
    if (s.size() < 600) continue;
    if (start_at_top && !started) p = start_at_top(L, s);
    started = true;
    // Coarse levels: tolerances scaled with the pixel size.
    const VecX tl = tol / L.scale;
    LevelResult r = alignLevel(L, s, warp, p, eps, tl, prior, o.iterations);
    p = r.p;
    out.iterations += r.iterations;
    if (l == 0) {
      out.fine = r;
      out.samples_fine = static_cast<int>(s.size());
    }
  }
  if (out.samples_fine == 0) out.fine.p = p;
  return out;
}

void checkInputs(const Camera& camera, const ImageViewU8& a, const ImageViewU8& b, const GroundPairOptions& o,
                 const char* what) {
  std::string why;
  if (!camera.isValid(&why)) throw InvalidArgument(std::string(what) + ": invalid camera: " + why);
  if (!o.isValid(&why)) throw InvalidArgument(std::string(what) + ": invalid options: " + why);
  if (!a.valid() || !b.valid()) throw InvalidArgument(std::string(what) + ": empty or invalid image view");
  if (a.width != camera.width || a.height != camera.height || b.width != camera.width || b.height != camera.height)
    throw InvalidArgument(fmt::format("{}: the images ({}x{}, {}x{}) must have the camera's size {}x{}", what, a.width,
                                      a.height, b.width, b.height, camera.width, camera.height));
}

/// Forward distance of the nearest ground the image sees (bottom centre), with 5 cm margin.
double nearestGround(const Camera& cam, const SE3d& T_BS) {
  const auto g = pixelToGround(cam, T_BS, Eigen::Vector2d(0.5 * (cam.width - 1), cam.height - 1.0));
  return g ? g->x() + 0.05 : 0.0;
}

/// Ground point in camera 0 for a ray, the plane n . p = -h (n in camera 0, pointing up).
inline bool planePoint(const Eigen::Vector3d& n, double h, const Eigen::Vector3d& ray, Eigen::Vector3d* p) {
  const double d = n.dot(ray);
  if (!(d < -1e-9)) return false;
  *p = (-h / d) * ray;
  return true;
}

}  // namespace

GroundPairMotion measureGroundPair(const Camera& camera, const SE3d& T_BS, const ImageViewU8& image0,
                                   const ImageViewU8& image1, const GroundPairOptions& options, const SE2d* start) {
  checkInputs(camera, image0, image1, options, "ground pair");
  GroundPairMotion res;
  const double h = T_BS.translation().z();
  if (!(h > 0.0)) throw InvalidArgument("ground pair: the camera must be above the ground (T_BS z > 0)");
  const Eigen::Vector3d n_c0 = T_BS.rotation().transpose() * Eigen::Vector3d::UnitZ();
  const bool att = options.estimate_attitude;
  const int np = att ? 5 : 3;
  const WarpFn warp = [&](const VecX& p, const std::vector<Sample>& s, std::vector<Eigen::Vector2d>* uv,
                          std::vector<char>* ok) {
    const SE3d T_b0_c1 = SE2d(p(0), p(1), p(2)).toSE3() *
                         SE3d::fromRollPitchYaw(att ? p(3) : 0.0, att ? p(4) : 0.0, 0.0) * T_BS;
    const SE3d T_c1_c0 = T_b0_c1.inverse() * T_BS;
    uv->resize(s.size());
    ok->assign(s.size(), 0);
    for (std::size_t k = 0; k < s.size(); ++k) {
      Eigen::Vector3d pc;
      if (!planePoint(n_c0, h, s[k].ray, &pc)) continue;
      (*ok)[k] = camera.project(T_c1_c0 * pc, &(*uv)[k]) ? 1 : 0;
    }
  };
  const std::vector<Level> levels = buildLevels(image0, image1, options.pyramid_levels);
  VecX p = VecX::Zero(np);
  if (start) p.head<3>() << start->x(), start->y(), start->theta();
  VecX eps(np), tol(np);
  eps.head<3>() << 1e-4, 1e-4, 1e-5;
  tol.head<3>() << 2e-5, 2e-5, 2e-7;
  Prior prior;
  if (att) {
    eps.tail<2>().setConstant(1e-5);
    tol.tail<2>().setConstant(2e-7);
    prior.weight = VecX::Zero(np);
    prior.centre = VecX::Zero(np);
    prior.weight.tail<2>().setConstant(1.0 / (options.attitude_prior_rad * options.attitude_prior_rad));
  }
  std::function<VecX(const Level&, const std::vector<Sample>&)> scan;
  if (!start) {
    scan = [&](const Level& L, const std::vector<Sample>& s) {
      // Scan forward motions: the smallest mean truncated absolute residual wins.
      VecX best = p;
      double best_cost = std::numeric_limits<double>::infinity();
      const double cap = 20.0;
      for (double x = options.scan_forward_min_m; x <= options.scan_forward_max_m + 1e-9;
           x += options.scan_forward_step_m) {
        VecX q = VecX::Zero(np);
        q(0) = x;
        const Eval ev = evaluate(L, s, warp, q, {}, nullptr, nullptr);
        // Mean over the samples that stay in image 1; at least a third of them must.
        if (3 * ev.e.size() < s.size()) continue;
        double cost = 0.0;
        for (double e : ev.e) cost += std::min(std::abs(e), cap);
        cost /= static_cast<double>(ev.e.size());
        if (cost < best_cost) {
          best_cost = cost;
          best = q;
        }
      }
      return best;
    };
  }
  const PyramidResult pr =
      alignPyramid(camera, T_BS, levels, options, warp, p, eps, tol, prior, nearestGround(camera, T_BS), scan);
  const LevelResult& f = pr.fine;
  res.alignment.samples = pr.samples_fine;
  res.alignment.inliers = f.n_in;
  res.alignment.rms_grey = f.rms_in;
  res.alignment.gain = f.gain;
  res.alignment.bias = f.bias;
  res.alignment.iterations = pr.iterations;
  res.alignment.converged = f.converged;
  if (pr.samples_fine == 0 || f.n_in < 100) {
    res.message = fmt::format("too few road pixels to align ({} samples, {} inliers)", pr.samples_fine, f.n_in);
    return res;
  }
  res.ok = true;
  res.T_b0_b1 = SE2d(f.p(0), f.p(1), f.p(2));
  if (att) {
    res.roll_rad = f.p(3);
    res.pitch_rad = f.p(4);
  }
  // Neighbouring samples are correlated (interpolation, the images' own blur): inflate by 4.
  const MatX C = f.H.inverse() * (4.0 * f.sigma * f.sigma);
  res.covariance = C.topLeftCorner<3, 3>();
  return res;
}

GroundPairFit fitGroundFromPair(const Camera& camera, const SE3d& T_BS_nominal, const ImageViewU8& image0,
                                const ImageViewU8& image1, const SE3d& T_c0_c1, const GroundPairOptions& options) {
  checkInputs(camera, image0, image1, options, "ground pair calibration");
  if (!T_c0_c1.translation().allFinite() || !T_c0_c1.quaternion().coeffs().allFinite())
    throw InvalidArgument("ground pair calibration: the known motion is not finite");
  GroundPairFit r;
  const MountReport nom = mountReport(T_BS_nominal);
  if (!(nom.height_m > 0.0)) throw InvalidArgument("ground pair calibration: the nominal height must be positive");
  if (T_c0_c1.translation().norm() < 1e-3) {
    r.problems.push_back("the known motion has no translation: the plane cannot be seen from one position");
    return r;
  }
  const SE3d T_c1_c0 = T_c0_c1.inverse();
  const WarpFn warp = [&](const VecX& p, const std::vector<Sample>& s, std::vector<Eigen::Vector2d>* uv,
                          std::vector<char>* ok) {
    const SE3d T_BS = cameraMountPose(0.0, 0.0, p(0), p(1), 0.0, p(2));
    const Eigen::Vector3d n_c0 = T_BS.rotation().transpose() * Eigen::Vector3d::UnitZ();
    uv->resize(s.size());
    ok->assign(s.size(), 0);
    for (std::size_t k = 0; k < s.size(); ++k) {
      Eigen::Vector3d pc;
      if (!planePoint(n_c0, p(0), s[k].ray, &pc)) continue;
      (*ok)[k] = camera.project(T_c1_c0 * pc, &(*uv)[k]) ? 1 : 0;
    }
  };
  const SE3d& T_window = T_BS_nominal;  // the road window, with the starting mounting
  const std::vector<Level> levels = buildLevels(image0, image1, options.pyramid_levels);
  VecX p(3), eps(3), tol(3);
  p << nom.height_m, nom.pitch_down_rad, nom.roll_rad;
  eps << 1e-4, 1e-5, 1e-5;
  tol << 2e-5, 2e-7, 2e-7;
  const PyramidResult pr =
      alignPyramid(camera, T_window, levels, options, warp, p, eps, tol, Prior{}, nearestGround(camera, T_window), {});
  const LevelResult& f = pr.fine;
  r.alignment.samples = pr.samples_fine;
  r.alignment.inliers = f.n_in;
  r.alignment.rms_grey = f.rms_in;
  r.alignment.gain = f.gain;
  r.alignment.bias = f.bias;
  r.alignment.iterations = pr.iterations;
  r.alignment.converged = f.converged;
  if (pr.samples_fine == 0 || f.n_in < 100) {
    r.problems.push_back(fmt::format("too few road pixels to align ({} samples, {} inliers)", pr.samples_fine, f.n_in));
    return r;
  }
  r.ok = true;
  r.photometric_height_m = f.p(0);
  r.pitch_down_rad = f.p(1);
  r.roll_rad = f.p(2);
  const MatX C = f.H.inverse() * (4.0 * f.sigma * f.sigma);
  r.std_dev = C.diagonal().cwiseMax(0.0).cwiseSqrt();
  // Height: the one at which the planar measurement of the pair gives the known translation.
  // For a fixed tilt every ground point, and so the measured translation, scales exactly with
  // the height; the measurement runs without the known motion (forward scan).
  // x, y and yaw are kept from the nominal mounting: the ground plane seen by the camera does
  // not depend on them (R_BS^T z_B involves only pitch and roll).
  const SE3d T_photo =
      cameraMountPose(nom.x_m, nom.y_m, r.photometric_height_m, r.pitch_down_rad, nom.yaw_rad, r.roll_rad);
  r.known_planar = planarMotionFromCamera(T_photo, T_c0_c1);
  r.check = measureGroundPair(camera, T_photo, image0, image1, options);
  r.height_m = r.photometric_height_m;
  if (!r.check.ok) {
    r.problems.push_back("the pair could not be measured with the fitted tilt: " + r.check.message);
  } else {
    const double tk = r.known_planar.translation().norm();
    const double tm = r.check.T_b0_b1.translation().norm();
    r.measured_translation_m = tm;
    r.known_translation_m = tk;
    r.check_heading_error_rad = normalizeAngle(r.check.T_b0_b1.theta() - r.known_planar.theta());
    if (options.scale_height_to_motion && tm > 0.0) r.height_m = r.photometric_height_m * tk / tm;
    if (std::abs(tm / tk - 1.0) > 0.03)
      r.problems.push_back(fmt::format("measured with the photometric fit, the pair's translation is {:.4f} m, the "
                                       "known one {:.4f} m ({:+.1f} %): the road is not one plane over the window, "
                                       "or the known motion does not match the images",
                                       tm, tk, 100.0 * (tm / tk - 1.0)));
  }
  r.T_BS = cameraMountPose(nom.x_m, nom.y_m, r.height_m, r.pitch_down_rad, nom.yaw_rad, r.roll_rad);
  r.known_planar = planarMotionFromCamera(r.T_BS, T_c0_c1);
  if (!f.converged) r.problems.push_back("the alignment did not converge");
  if (r.std_dev(0) > 0.01 * r.height_m)
    r.problems.push_back(fmt::format("the height is uncertain (std {:.1f} mm)", 1e3 * r.std_dev(0)));
  const double inlier_fraction = static_cast<double>(f.n_in) / std::max(1, f.n);
  if (inlier_fraction < 0.5)
    r.problems.push_back(fmt::format("only {:.0f} % of the road pixels follow the plane", 100.0 * inlier_fraction));
  if (std::abs(r.pitch_down_rad - nom.pitch_down_rad) > deg2rad(10.0) ||
      std::abs(r.roll_rad - nom.roll_rad) > deg2rad(10.0))
    r.problems.push_back("the tilt moved more than 10 deg from the nominal one");
  r.trustworthy = r.problems.empty();
  return r;
}

}  // namespace agrivo::calib
