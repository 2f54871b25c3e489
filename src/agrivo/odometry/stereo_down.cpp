#include "agrivo/odometry/stereo_down.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "agrivo/camera/undistort.h"
#include "agrivo/core/check.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/odometry/stereo_direct.h"
#include "agrivo/odometry/stereo_match.h"

namespace agrivo {

using stereo_detail::GateOptions;
using stereo_detail::IntPeak;
using stereo_detail::NccSurface;
using stereo_detail::Template;

// ---- options ----

StereoDownOptions StereoDownOptions::seedPreset() {
  StereoDownOptions o;
  o.window_size = 51;
  o.windows_x = 1;
  o.windows_y = 1;
  o.predict_motion = false;
  o.search_radius_px = 32;
  o.initial_search_radius_px = 32;
  o.missing_frame_search_growth = 1.0;
  o.keyframes = false;
  o.disparity_rows_px = 3;
  o.refine_iterations = 0;
  o.estimate_heading = false;
  o.min_windows = 1;
  o.min_peak = -1.0;  // the paper rejects nothing: the gate always picks a peak
  o.max_disparity_y_px = 1e3;  // d_zy monitored, not gated
  o.keyframe_min_peak = 0.0;
  o.stereo_lr_check_px = 0.0;
  o.direct_refinement = false;
  o.direct_fast_path = false;
  o.initial_coarse_to_fine = false;
  return o;
}

StereoDownOptions StereoDownOptions::defaultPreset() { return StereoDownOptions{}; }

bool StereoDownOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  auto fin = [](double v) { return std::isfinite(v); };
  if (window_size < 7 || window_size % 2 == 0) return fail("window_size must be odd and >= 7");
  if (window_size > 201) return fail("window_size must be <= 201");
  if (windows_x < 1 || windows_y < 1 || windows_x * windows_y > 400)
    return fail("windows_x, windows_y must be >= 1 (at most 400 windows)");
  if (!(grid_extent > 0.0 && grid_extent <= 1.0)) return fail("grid_extent must be in (0, 1]");
  if (!(min_texture_std >= 0.0) || !fin(min_texture_std)) return fail("min_texture_std must be >= 0");
  if (search_radius_px < 1 || search_radius_px > 256) return fail("search_radius_px must be in [1, 256]");
  if (initial_search_radius_px < 1 || initial_search_radius_px > 256)
    return fail("initial_search_radius_px must be in [1, 256]");
  if (coarse_search_scale < 1 || coarse_search_scale > 32)
    return fail("coarse_search_scale must be in [1, 32]");
  if (initial_fine_radius_px < 2 || initial_fine_radius_px > 64)
    return fail("initial_fine_radius_px must be in [2, 64]");
  if (coarse_window_size < 7 || coarse_window_size % 2 == 0 || coarse_window_size > 201)
    return fail("coarse_window_size must be odd and in [7, 201]");
  if (!(missing_frame_search_growth >= 0.0 && missing_frame_search_growth <= 10.0))
    return fail("missing_frame_search_growth must be in [0, 10]");
  if (!(missing_frame_ratio > 1.0) || !fin(missing_frame_ratio))
    return fail("missing_frame_ratio must be > 1");
  if (!(keyframe_min_peak >= -1.0 && keyframe_min_peak < 1.0))
    return fail("keyframe_min_peak must be in [-1, 1)");
  if (!(keyframe_min_fraction > 0.0 && keyframe_min_fraction <= 1.0))
    return fail("keyframe_min_fraction must be in (0, 1]");
  if (!(min_height_m > 0.0) || !fin(min_height_m)) return fail("min_height_m must be > 0");
  if (!(max_height_m > min_height_m) || !fin(max_height_m))
    return fail("max_height_m must be > min_height_m");
  if (disparity_search_radius_px < 1 || disparity_search_radius_px > 256)
    return fail("disparity_search_radius_px must be in [1, 256]");
  if (keyframe_disparity_radius_px < 1 || keyframe_disparity_radius_px > 256)
    return fail("keyframe_disparity_radius_px must be in [1, 256]");
  if (disparity_rows_px < 1 || disparity_rows_px > 32) return fail("disparity_rows_px must be in [1, 32]");
  if (!(stereo_lr_check_px >= 0.0) || !fin(stereo_lr_check_px))
    return fail("stereo_lr_check_px must be >= 0");
  if (!(max_disparity_y_px > 0.0) || !fin(max_disparity_y_px))
    return fail("max_disparity_y_px must be > 0");
  if (!(gate_range >= 0.0 && gate_range <= 2.0)) return fail("gate_range must be in [0, 2]");
  if (!(gate_distance_weight >= 0.0) || !fin(gate_distance_weight))
    return fail("gate_distance_weight must be >= 0");
  if (!(min_peak >= -1.0 && min_peak < 1.0)) return fail("min_peak must be in [-1, 1)");
  if (refine_iterations < 0 || refine_iterations > 100) return fail("refine_iterations must be in [0, 100]");
  if (!(outlier_threshold_sigma > 0.0) || !fin(outlier_threshold_sigma))
    return fail("outlier_threshold_sigma must be > 0");
  if (!(outlier_threshold_m > 0.0) || !fin(outlier_threshold_m))
    return fail("outlier_threshold_m must be > 0");
  if (min_windows < 1) return fail("min_windows must be >= 1");
  if (estimate_heading && min_windows < 2)
    return fail("min_windows must be >= 2 when the heading is estimated");
  if (direct_cell_px < 2 || direct_cell_px > 64) return fail("direct_cell_px must be in [2, 64]");
  if (!(direct_keyframe_rms_ratio > 1.0) || !fin(direct_keyframe_rms_ratio))
    return fail("direct_keyframe_rms_ratio must be > 1");
  if (direct_stereo_window < 5 || direct_stereo_window > 31 || direct_stereo_window % 2 == 0)
    return fail("direct_stereo_window must be odd and in [5, 31]");
  if (!(direct_min_gradient > 0.0) || !fin(direct_min_gradient))
    return fail("direct_min_gradient must be > 0");
  if (!(direct_highpass_sigma >= 0.0 && direct_highpass_sigma <= 100.0))
    return fail("direct_highpass_sigma must be in [0, 100]");
  if (!(max_tilt_deg > 0.0 && max_tilt_deg < 80.0)) return fail("max_tilt_deg must be in (0, 80)");
  if (!(speed_warning_fraction > 0.0) || !fin(speed_warning_fraction))
    return fail("speed_warning_fraction must be > 0");
  return true;
}

// ---- implementation ----

namespace {

/// Matching precision assumed for weighting the 3D points (px): the same for position and
/// disparity (documented in docs/odometry_stereo.md).
constexpr double kSigmaPx = 0.1;

SE3d scaleMotion(const SE3d& T, double s) { return SE3d::exp(s * T.log()); }

using stereo_detail::median;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// Weighted rigid fit p_K ~ T p_V: Gauss-Newton on T (left perturbation, twist (rho, phi))
/// from T0, with the information matrices W of the residuals.
/// A weak prior towards T_prior on the roll, pitch and height change (sigma 0.03 rad,
/// 0.02 m) keeps windows on one line (a degenerate set) from tilting the fit.
SE3d weightedRigidFit(const std::vector<Eigen::Vector3d>& pk, const std::vector<Eigen::Vector3d>& pv,
                      const std::vector<Eigen::Matrix3d>& W, const std::vector<int>& idx, SE3d T,
                      const SE3d& T_prior) {
  Eigen::Matrix<double, 6, 1> lambda;
  lambda << 0, 0, 1.0 / (0.02 * 0.02), 1.0 / (0.03 * 0.03), 1.0 / (0.03 * 0.03), 0;
  for (int it = 0; it < 8; ++it) {
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (int i : idx) {
      const std::size_t k = static_cast<std::size_t>(i);
      const Eigen::Vector3d q = T * pv[k];
      const Eigen::Vector3d r = pk[k] - q;
      Eigen::Matrix<double, 3, 6> J;
      J.leftCols<3>().setIdentity();
      J.rightCols<3>() = -skew(q);
      H += J.transpose() * W[k] * J;
      g += J.transpose() * W[k] * r;
    }
    const Eigen::Matrix<double, 6, 1> e_prior = (T_prior * T.inverse()).log();
    H += lambda.asDiagonal();
    g += lambda.asDiagonal() * e_prior;
    const Eigen::Matrix<double, 6, 1> d = H.ldlt().solve(g);
    if (!d.allFinite()) break;
    T = SE3d::exp(d) * T;
    if (d.norm() < 1e-10) break;
  }
  return T;
}

/// Planar rigid fit of the xy parts: p_K ~ R(theta) p_V + t (2D Procrustes).
SE2d procrustes2(const std::vector<Eigen::Vector3d>& pk, const std::vector<Eigen::Vector3d>& pv,
                 const std::vector<int>& idx) {
  Eigen::Vector2d ck = Eigen::Vector2d::Zero(), cv = Eigen::Vector2d::Zero();
  for (int i : idx) {
    ck += pk[static_cast<std::size_t>(i)].head<2>();
    cv += pv[static_cast<std::size_t>(i)].head<2>();
  }
  ck /= static_cast<double>(idx.size());
  cv /= static_cast<double>(idx.size());
  double sc = 0.0, ss = 0.0;
  for (int i : idx) {
    const Eigen::Vector2d a = pv[static_cast<std::size_t>(i)].head<2>() - cv;
    const Eigen::Vector2d b = pk[static_cast<std::size_t>(i)].head<2>() - ck;
    sc += a.dot(b);
    ss += a.x() * b.y() - a.y() * b.x();
  }
  const double th = idx.size() >= 2 ? std::atan2(ss, sc) : 0.0;
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(th).toRotationMatrix();
  const Eigen::Vector2d t = ck - R * cv;
  return SE2d(t.x(), t.y(), th);
}

// Mono, yaw without heights: a planar step (yaw psi, translation t) moves a ground or plant
// point seen along body ray r_K (keyframe) and r_V (now), both scaled to z = -1, so that
// lambda (r_K - R(psi) r_V)_xy = (R(psi) - I) c_xy + t = u for its own unknown vertical
// distance lambda (c: the camera centre). So every q_i = (r_K - R r_V)_xy is parallel to one
// u: psi is the rotation that makes them so (the direction of u, for a psi, the weighted
// principal direction of the q_i), whatever each point's height; |u| then takes the ground's
// lambda (the camera height) on the median window. Robust: Huber on the perpendicular
// residual (f * (q_i x u^), px), then points beyond max(3 px, 3 x the median) dropped.
struct DepthFreeFit {
  bool ok = false;
  double psi = 0.0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  std::vector<int> inliers;
};

DepthFreeFit depthFreeYaw(const std::vector<Eigen::Vector3d>& rk, const std::vector<Eigen::Vector3d>& rv,
                          const Eigen::Vector3d& c, double f, double psi0, int min_points) {
  DepthFreeFit out;
  const std::size_t n = rk.size();
  if (static_cast<int>(n) < std::max(min_points, 3)) return out;
  std::vector<double> w(n, 1.0);
  std::vector<char> use(n, 1);
  std::vector<Eigen::Vector2d> q(n);
  // q_i for psi (one sine and cosine for all windows).
  auto setQ = [&](double psi) {
    const double cs = std::cos(psi), sn = std::sin(psi);
    for (std::size_t i = 0; i < n; ++i)
      q[i] = rk[i].head<2>() - Eigen::Vector2d(cs * rv[i].x() - sn * rv[i].y(), sn * rv[i].x() + cs * rv[i].y());
  };
  // Direction of u for the current q (principal direction of the weighted q_i, signed as
  // their mean).
  auto direction = [&] {
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      if (!use[i]) continue;
      S += w[i] * q[i] * q[i].transpose();
      m += w[i] * q[i];
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
    Eigen::Vector2d d = es.eigenvectors().col(1);
    if (d.dot(m) < 0) d = -d;
    return d;
  };
  // Perpendicular residual of window i to direction d (px).
  auto across = [&](std::size_t i, const Eigen::Vector2d& d) { return f * (q[i].x() * d.y() - q[i].y() * d.x()); };
  auto cost = [&](double psi) {
    setQ(psi);
    const Eigen::Vector2d d = direction();
    double cst = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      if (use[i]) cst += w[i] * across(i, d) * across(i, d);
    return cst;
  };
  // Golden-section search for psi within +-5 deg of psi0 (the cost is smooth and, for the
  // motions a frame allows, has one minimum there).
  auto minimise = [&](double lo, double hi) {
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double a = lo, b = hi, x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = cost(x1), f2 = cost(x2);
    for (int it = 0; it < 60 && b - a > 1e-7; ++it) {
      if (f1 < f2) {
        b = x2;
        x2 = x1;
        f2 = f1;
        x1 = b - g * (b - a);
        f1 = cost(x1);
      } else {
        a = x1;
        x1 = x2;
        f1 = f2;
        x2 = a + g * (b - a);
        f2 = cost(x2);
      }
    }
    return 0.5 * (a + b);
  };
  const double span = deg2rad(5.0);
  double psi = minimise(psi0 - span, psi0 + span);
  std::vector<double> e(n), ein;
  for (int round = 0; round < 6; ++round) {
    setQ(psi);
    const Eigen::Vector2d d = direction();
    ein.clear();
    for (std::size_t i = 0; i < n; ++i) {
      e[i] = std::abs(across(i, d));
      if (use[i]) ein.push_back(e[i]);
    }
    const double thr = std::max(3.0, 3.0 * median(ein));
    const double k = std::max(1.0, 1.4826 * median(ein));
    for (std::size_t i = 0; i < n; ++i) {
      use[i] = e[i] <= thr;
      w[i] = e[i] <= k ? 1.0 : k / e[i];
    }
    psi = minimise(psi - 0.5 * span, psi + 0.5 * span);
  }
  setQ(psi);
  const Eigen::Vector2d d = direction();
  std::vector<double> len;
  for (std::size_t i = 0; i < n; ++i)
    if (use[i]) {
      out.inliers.push_back(static_cast<int>(i));
      len.push_back(c.z() * q[i].dot(d));
    }
  if (static_cast<int>(out.inliers.size()) < min_points) return out;
  const Eigen::Vector2d u = median(len) * d;
  const double cs = std::cos(psi), sn = std::sin(psi);
  const Eigen::Vector2d Rc(cs * c.x() - sn * c.y(), sn * c.x() + cs * c.y());
  out.t = u - (Rc - c.head<2>());
  out.psi = psi;
  out.ok = true;
  return out;
}

}  // namespace

struct StereoDownOdometer::Impl {
  StereoDownOptions opt;
  bool is_stereo = false;
  // Working (rectified / undistorted) geometry.
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double cx1 = 0;        ///< right camera's principal point column (rectified)
  double baseline = 0;   ///< rectified baseline (m)
  SE3d T_B_R0;           ///< working left camera in the body frame
  bool remap = false;
  UndistortMaps maps0, maps1;
  cv::Mat work0, work1;

  struct KfWindow {
    Template tpl;
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< template centre (px)
    Eigen::Vector3d p_K = Eigen::Vector3d::Zero();  ///< ground point in the keyframe body frame
    double depth = 0.0;                             ///< along the optical axis (m)
    double disparity = 0.0;
    double disparity_y = 0.0;
  };
  struct Keyframe {
    SE3d T_W_K;
    std::vector<KfWindow> windows;
    double ext_heading = 0.0;
    cv::Mat coarse;  ///< the working left image downsampled (coarse_search_scale > 1)
    cv::Mat half;    ///< the working left image at half resolution (initial_coarse_to_fine)
    /// Windows not matched yet (a keyframe of the fast path, which does not use them): the
    /// working pair kept, so that they can be matched when the fallback needs them (the
    /// buffers stay allocated from keyframe to keyframe; valid only while pending).
    bool windows_pending = false;
    bool pending_depth_trusted = false;
    cv::Mat left, right;
  };

  // State.
  bool initialized = false;
  std::size_t frame_index = 0;
  TimeNs last_t_ns = 0;
  std::vector<double> intervals;  ///< last frame intervals (s)
  Keyframe kf;
  SE3d T_K_V;            ///< current vehicle in the keyframe
  SE3d T_W_V;            ///< current vehicle in the world
  SE2d pose2;            ///< planar pose
  SE3d last_step;        ///< T_prev_curr of the last measured step
  double last_dt = 0.0;  ///< its interval (s)
  bool have_velocity = false;
  Eigen::Vector2d last_shift = Eigen::Vector2d::Zero();  ///< seed gate: previous match (px)
  double last_disparity = 0.0;                           ///< seed gate: previous disparity
  double last_depth = 0.0;                               ///< median depth of the last frame (m)
  double ext_heading = 0.0;
  MotionSinceMark since_mark;
  // Direct refinement (stereo_direct.h): the keyframe's points.
  stereo_detail::DirectKeyframe direct;
  stereo_detail::DirectOptions dopt;
  stereo_detail::DirectGeometry dgeom;
  double direct_ground_z = 0.0;  ///< median body z of the direct points in the keyframe (m)
  double direct_first_rms = 0.0;  ///< residual rms of the first frame aligned to the keyframe
  /// Whether direct.track() aligned this frame's left image (whose filtered stages the next
  /// keyframe built from it then reuses).
  bool direct_tracked_left = false;
  /// Disparity range and mean of the last keyframe windows matched (px; 0 = none), and the
  /// median disparity of the last keyframe's points.
  double window_range_lo = 0.0, window_range_hi = 0.0, window_mean_disparity = 0.0;
  double direct_median_disparity = 0.0;

  /// Whether the direct refinement runs (stereo, heading estimated, option on).
  bool directOn() const { return is_stereo && opt.estimate_heading && opt.direct_refinement; }

  /// The direct refinement needs its points in view: a new keyframe before they run out
  /// (fewer than keyframe_min_fraction of the keyframe's, or twice the minimum, are left).
  bool directPointsRunOut(int points_in_view) const {
    return directOn() && direct.size() > 0 &&
           (points_in_view < 2 * dopt.min_points || points_in_view < opt.keyframe_min_fraction * direct.size());
  }

  /// How many of the keyframe points p_K (body frame) stay inside the image, with the
  /// window's and the search's margin, at the keyframe-to-vehicle pose T_next.
  int windowsStaying(const SE3d& T_next, const std::vector<const Eigen::Vector3d*>& p_K) const {
    const SE3d T_R0_B = T_B_R0.inverse();
    const int margin = opt.window_size / 2 + opt.search_radius_px + 2;
    int stay = 0;
    for (const Eigen::Vector3d* p : p_K) {
      const Eigen::Vector3d p_R0 = T_R0_B * (T_next.inverse() * *p);
      if (p_R0.z() <= 0) continue;
      const double u = fx * p_R0.x() / p_R0.z() + cx, v = fy * p_R0.y() / p_R0.z() + cy;
      if (u >= margin && v >= margin && u < width - margin && v < height - margin) ++stay;
    }
    return stay;
  }

  /// A covariance of (x, y, theta) of T_K_V rotated into the previous vehicle frame (the
  /// step's frame).
  Eigen::Matrix3d intoPreviousFrame(const Eigen::Matrix3d& cov_K, const SE3d& T_W_Vprev) const {
    const double th = SE2d::fromSE3(kf.T_W_K.inverse() * T_W_Vprev).theta();
    Eigen::Matrix3d Rt = Eigen::Matrix3d::Identity();
    Rt.topLeftCorner<2, 2>() = Eigen::Rotation2Dd(-th).toRotationMatrix();
    return Rt * cov_K * Rt.transpose();
  }

  void checkGround(const SE3d& T_B_S, const char* which) const {
    const Eigen::Vector3d axis = T_B_S.rotation() * Eigen::Vector3d::UnitZ();
    const double down = -axis.z();
    if (!(down > std::cos(deg2rad(opt.max_tilt_deg))))
      throw InvalidArgument(std::string("StereoDownOdometer: ") + which +
                            " does not look at the ground (optical axis " +
                            std::to_string(rad2deg(std::acos(std::clamp(down, -1.0, 1.0)))) +
                            " deg from straight down, max_tilt_deg " +
                            std::to_string(opt.max_tilt_deg) + ")");
    if (!(T_B_S.translation().z() > 0.0))
      throw InvalidArgument(std::string("StereoDownOdometer: ") + which +
                            " is not above the ground (T_BS z <= 0)");
  }

  void validateOptions() const {
    std::string why;
    if (!opt.isValid(&why)) throw InvalidArgument("StereoDownOptions: " + why);
  }

  void reset() {
    initialized = false;
    frame_index = 0;
    last_t_ns = 0;
    intervals.clear();
    kf = Keyframe{};
    direct.clear();
    T_K_V = T_W_V = SE3d();
    pose2 = SE2d();
    last_step = SE3d();
    last_dt = 0.0;
    have_velocity = false;
    last_shift.setZero();
    last_disparity = 0.0;
    last_depth = 0.0;
    window_range_lo = window_range_hi = window_mean_disparity = 0.0;
    direct_median_disparity = 0.0;
    since_mark.mark(SE2d());
  }

  Eigen::Vector3d rayR0(const Eigen::Vector2d& uv) const {
    return {(uv.x() - cx) / fx, (uv.y() - cy) / fy, 1.0};
  }

  /// Ground point of a working pixel in mono mode (plane z_B = 0); empty if the ray misses.
  std::optional<Eigen::Vector3d> monoPoint(const Eigen::Vector2d& uv, double* depth) const {
    const Eigen::Vector3d r = rayR0(uv);
    const Eigen::Vector3d rb = T_B_R0.rotation() * r;
    if (!(rb.z() < -1e-9)) return std::nullopt;
    const double s = -T_B_R0.translation().z() / rb.z();
    if (!(s > 0)) return std::nullopt;
    *depth = s;  // r has unit z: s is the depth along the optical axis
    return T_B_R0.translation() + s * rb;
  }

  struct StereoMatch {
    bool ok = false;
    double d = 0.0, dy = 0.0, peak = 0.0;
  };

  /// Disparity of the template (cut from the left image) in the right image.
  StereoMatch matchStereo(const Template& tpl, const ImageViewU8& leftImage, const ImageViewU8& right,
                          double d_pred, int radius, double d_expected) const {
    StereoMatch m;
    double d_lo, d_hi;
    if (d_pred > 0) {
      d_lo = d_pred - radius;
      d_hi = d_pred + radius;
    } else {
      d_lo = fx * baseline / opt.max_height_m;
      d_hi = fx * baseline / opt.min_height_m;
    }
    const double off = cx - cx1;  // disparity of a point at infinity
    const int x_lo = static_cast<int>(std::floor(tpl.x - (d_hi + off)));
    const int x_hi = static_cast<int>(std::ceil(tpl.x - (d_lo + off)));
    const int rows = opt.disparity_rows_px;
    NccSurface s;
    if (!stereo_detail::nccSurface(tpl, right, x_lo, tpl.y - rows, x_hi - x_lo + 1, 2 * rows + 1,
                                   &s))
      return m;
    GateOptions gate{opt.gate_range, opt.gate_distance_weight};
    const double de = d_expected > 0 ? d_expected : (d_pred > 0 ? d_pred : 0.5 * (d_lo + d_hi));
    const Eigen::Vector2d expected(tpl.x - (de + off) - s.x0, tpl.y - s.y0);
    const IntPeak p = stereo_detail::selectPeak(s, expected, gate);
    if (!p.valid || p.value < opt.min_peak) return m;
    Eigen::Vector2d o;
    Eigen::Matrix2d A;
    double val;
    const bool para = stereo_detail::paraboloidPeak(s, p.i, p.j, &o, &A, &val);
    Eigen::Vector2d pos(s.x0 + p.i + o.x(), s.y0 + p.j + o.y());
    bool refined = false;
    if (opt.refine_iterations > 0) {
      Eigen::Vector2d r = pos;
      if (stereo_detail::refineTranslation(tpl, right, &r, opt.refine_iterations) &&
          (r - pos).norm() < 1.0) {
        pos = r;
        refined = true;
      }
    }
    // Neither a proper paraboloid peak along the epipolar line (a ridge, or its top outside
    // the 3x3 cells) nor a converged refinement: no disparity.
    const bool proper = para && A(0, 0) > 1e-3 && o.cwiseAbs().maxCoeff() < 0.999;
    if (opt.strict_stereo_peaks && !refined && !proper) return m;
    m.d = tpl.x - pos.x() - off;
    m.dy = pos.y() - tpl.y;
    m.peak = p.value;
    if (opt.stereo_lr_check_px > 0) {
      // Left-right check: the right window matched back into the left image must land where
      // the left window was (occlusions and mixed depths fail it).
      Template back;
      const int bx = static_cast<int>(std::lround(pos.x())), by = static_cast<int>(std::lround(pos.y()));
      NccSurface sb;
      if (!stereo_detail::cutTemplate(right, bx, by, tpl.n, &back) ||
          !stereo_detail::nccSurface(back, leftImage, tpl.x - 3, tpl.y - 1, 7, 3, &sb))
        return m;
      const IntPeak pb = stereo_detail::selectPeak(sb, Eigen::Vector2d(3, 1), GateOptions{0.0, 0.0});
      if (!pb.valid || pb.at_border) return m;
      Eigen::Vector2d ob;
      Eigen::Matrix2d Ab;
      double vb;
      stereo_detail::paraboloidPeak(sb, pb.i, pb.j, &ob, &Ab, &vb);
      // The right window at bx (pos.x - bx px from the forward match) must come back at
      // tpl.x - (pos.x - bx) in the left image.
      const double back_x = sb.x0 + pb.i + ob.x();
      if (std::abs((back_x - tpl.x) + (pos.x() - bx)) > opt.stereo_lr_check_px) return m;
    }
    // A match on the edge of a predicted range may be a clipped peak: not trusted.
    m.ok = std::abs(m.dy) <= opt.max_disparity_y_px && m.d > 0 && !(d_pred > 0 && p.i == 0) &&
           !(d_pred > 0 && p.i == s.w - 1);
    return m;
  }

  /// Makes the current frame the keyframe: windows over the grid, each with its height, and
  /// the direct refinement's points. depth_trusted: the last depth (from a well tracked frame)
  /// may narrow the disparity search. lazy_windows (fast path): the windows are matched only
  /// when the fallback needs them (ensureWindows), the points' disparity range then taken from
  /// the previous keyframe's points (disparity prior) or else from the last windows matched;
  /// not when that range is stale (the last keyframe's points lie more than 5 % from it in
  /// median disparity) or the points cannot be built without them.
  void makeKeyframe(const ImageViewU8& left, const ImageViewU8& right, bool depth_trusted,
                    bool lazy_windows = false) {
    // The previous keyframe's camera as seen from this one (for the points' disparity prior).
    const SE3d T_C_Kprev = T_B_R0.inverse() * T_K_V.inverse() * T_B_R0;
    const bool prior = depth_trusted && opt.direct_disparity_prior;
    kf.windows.clear();
    kf.windows_pending = false;
    kf.coarse = downsample(left);
    kf.T_W_K = T_W_V;
    kf.ext_heading = ext_heading;
    T_K_V = SE3d();
    // The points' disparity range: from the previous keyframe's points when the prior is on,
    // else from the last windows matched (not when they are stale).
    double prior_lo = 0, prior_hi = 0;
    const bool prior_range = prior && directOn() &&
                             direct.disparityRange(T_C_Kprev, dgeom, width, height, dopt.min_points, &prior_lo, &prior_hi);
    const bool lazy = lazy_windows && directOn() &&
                      (prior_range || (window_range_hi > 0 && std::abs(direct_median_disparity - window_mean_disparity) <=
                                                                  0.05 * window_mean_disparity));
    if (lazy) {
      kf.windows_pending = true;
      kf.pending_depth_trusted = depth_trusted;
      viewMat(left).copyTo(kf.left);
      viewMat(right).copyTo(kf.right);
    } else {
      matchWindows(left, right, depth_trusted);
    }
    buildDirect(left, right, prior ? &T_C_Kprev : nullptr, prior_range ? prior_lo : 0.0, prior_range ? prior_hi : 0.0);
    if (lazy && direct.size() == 0) ensureWindows();
  }

  /// An 8-bit cv::Mat header over a view's pixels, and a view of an 8-bit cv::Mat (no copies).
  static cv::Mat viewMat(const ImageViewU8& v) {
    return cv::Mat(v.height, v.width, CV_8UC1, const_cast<std::uint8_t*>(v.data), static_cast<std::size_t>(v.stride_bytes));
  }
  static ImageViewU8 matView(const cv::Mat& m) {
    return ImageViewU8(m.ptr<std::uint8_t>(0), m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step[0]));
  }

  /// Matches the windows of a keyframe whose windows are pending.
  void ensureWindows() {
    if (!kf.windows_pending) return;
    kf.windows_pending = false;
    matchWindows(matView(kf.left), matView(kf.right), kf.pending_depth_trusted);
  }

  /// The keyframe's windows (kf.windows) from its pair.
  void matchWindows(const ImageViewU8& left, const ImageViewU8& right, bool depth_trusted) {
    kf.windows.clear();
    kf.half = coarseToFineOn() ? halfImage(left) : cv::Mat();
    const int n = opt.window_size, half = n / 2;
    std::vector<double> depths;
    // Columns whose window is also seen by the right camera: u - d >= half (with 15 % margin
    // for a higher ground); the disparity from the last height, else from a centre window.
    double u_lo = half + 1.0, u_hi = width - 2.0 - half;
    if (is_stereo && opt.windows_x > 1) {
      double d_hint = last_depth > 0 && depth_trusted ? fx * baseline / last_depth : 0.0;
      Template c;
      if (d_hint <= 0 && stereo_detail::cutTemplate(left, width / 2 - half, height / 2 - half, n, &c)) {
        const StereoMatch m = matchStereo(c, left, right, 0.0, 0, 0.0);
        if (m.ok) d_hint = m.d;
      }
      u_lo = std::min(u_hi - 1.0, u_lo + 1.15 * d_hint + (cx - cx1));
    }
    for (int gy = 0; gy < opt.windows_y; ++gy)
      for (int gx = 0; gx < opt.windows_x; ++gx) {
        const double span_x = opt.grid_extent * (u_hi - u_lo), span_y = opt.grid_extent * (height - n);
        const double u = opt.windows_x > 1 ? 0.5 * (u_lo + u_hi) + (gx / (opt.windows_x - 1.0) - 0.5) * span_x
                                           : 0.5 * (width - 1);
        const double v = 0.5 * (height - 1) +
                         (opt.windows_y > 1 ? (gy / (opt.windows_y - 1.0) - 0.5) * span_y : 0.0);
        KfWindow w;
        const int tx = static_cast<int>(std::lround(u)) - half;
        const int ty = static_cast<int>(std::lround(v)) - half;
        if (!stereo_detail::cutTemplate(left, tx, ty, n, &w.tpl)) continue;
        if (w.tpl.stddev < opt.min_texture_std) continue;
        w.uv = Eigen::Vector2d(tx + half, ty + half);
        if (is_stereo) {
          const bool hint = opt.predict_motion && last_depth > 0 && depth_trusted;
          const double d_pred = hint ? fx * baseline / last_depth : 0.0;
          const double d_exp = opt.predict_motion ? d_pred : last_disparity;
          // Around the last height (trusted), then over the whole range.
          StereoMatch m =
              matchStereo(w.tpl, left, right, d_pred, opt.keyframe_disparity_radius_px, d_exp);
          if (!m.ok && hint) m = matchStereo(w.tpl, left, right, 0.0, 0, 0.0);
          if (!m.ok) continue;
          w.disparity = m.d;
          w.disparity_y = m.dy;
          w.depth = fx * baseline / m.d;
          w.p_K = T_B_R0 * (w.depth * rayR0(w.uv));
        } else {
          const auto p = monoPoint(w.uv, &w.depth);
          if (!p) continue;
          w.p_K = *p;
        }
        depths.push_back(w.depth);
        kf.windows.push_back(std::move(w));
      }
    if (!depths.empty()) last_depth = median(depths);
    if (is_stereo && !kf.windows.empty()) {
      double s = 0;
      for (const auto& w : kf.windows) s += w.disparity;
      last_disparity = s / static_cast<double>(kf.windows.size());
    }
    // The windows' disparity range: the points' search range of this keyframe and of the
    // lazy ones after it.
    if (is_stereo && !kf.windows.empty()) {
      double wlo = 1e300, whi = 0;
      for (const auto& w : kf.windows) {
        wlo = std::min(wlo, w.disparity);
        whi = std::max(whi, w.disparity);
      }
      window_range_lo = wlo;
      window_range_hi = whi;
      window_mean_disparity = last_disparity;
    } else {
      window_range_lo = window_range_hi = 0.0;
    }
  }

  /// The direct refinement's points of the keyframe (none when the refinement is off);
  /// T_C_Kprev: this camera <- the previous keyframe's, for the disparity prior (optional);
  /// range_hi > 0: the disparity range of the previous keyframe's points seen from here,
  /// instead of the windows'.
  void buildDirect(const ImageViewU8& left, const ImageViewU8& right, const SE3d* T_C_Kprev = nullptr,
                   double range_lo = 0.0, double range_hi = 0.0) {
    direct_first_rms = 0.0;
    if (!directOn()) {
      direct.clear();
      return;
    }
    // (build() replaces the points; they are kept until then for the prior.)
    // Points' disparities searched from 0.75 x the smallest to 1.3 x the largest of the
    // previous keyframe's points or of the windows (plants above, holes below them), within
    // the height range (and where the prior applies, near the points around each one).
    const double d_min = fx * baseline / opt.max_height_m, d_max = fx * baseline / opt.min_height_m;
    double lo = d_min, hi = d_max;
    if (range_hi > 0) {
      lo = std::max(d_min, 0.75 * range_lo);
      hi = std::min(d_max, 1.3 * range_hi);
    } else if (window_range_hi > 0) {
      lo = std::max(d_min, 0.75 * window_range_lo);
      hi = std::min(d_max, 1.3 * window_range_hi);
    }
    if (!(hi > lo)) direct.clear();
    if (hi > lo && direct.build(left, right, dgeom, lo, hi, dopt, direct_tracked_left, T_C_Kprev) > 0) {
      std::vector<double> z, d;
      for (const Eigen::Vector3d& P : direct.points()) {
        z.push_back((T_B_R0 * P).z());
        d.push_back(fx * baseline / P.z());
      }
      direct_ground_z = median(z);
      direct_median_disparity = median(d);
    }
  }

  bool coarseToFineOn() const { return opt.predict_motion && opt.initial_coarse_to_fine; }

  /// The image at half resolution (2x2 averages); pixel (i, j) covers full-resolution pixels
  /// 2i..2i+1, 2j..2j+1, so full-resolution coordinate u is (u + 0.5) / 2 - 0.5 there.
  static cv::Mat halfImage(const ImageViewU8& img) {
    cv::Mat out;
    cv::resize(viewMat(img), out, cv::Size(img.width / 2, img.height / 2), 0, 0, cv::INTER_AREA);
    return out;
  }

  /// The image downsampled by coarse_search_scale (area average); empty when that is 1.
  cv::Mat downsample(const ImageViewU8& img) const {
    cv::Mat out;
    const int s = opt.coarse_search_scale;
    if (s <= 1) return out;
    const int w = img.width / s, h = img.height / s;
    if (w < opt.coarse_window_size + 2 || h < opt.coarse_window_size + 2) return out;
    cv::resize(viewMat(img), out, cv::Size(w, h), 0, 0, cv::INTER_AREA);
    return out;
  }

  /// Coarse search (no prediction): every keyframe window, cut from the downsampled keyframe,
  /// is matched over the whole downsampled current image (highest NCC peak, sub-pixel by the
  /// paraboloid); the shift (full-resolution px) that most windows agree on within 1.5 coarse
  /// px, as the median of those windows. Empty when fewer than two windows agree.
  std::optional<Eigen::Vector2d> coarseShift(const ImageViewU8& left) const {
    if (kf.coarse.empty()) return std::nullopt;
    const cv::Mat cur = downsample(left);
    if (cur.size() != kf.coarse.size()) return std::nullopt;
    const int s = opt.coarse_search_scale, nc = opt.coarse_window_size, hc = nc / 2;
    const ImageViewU8 kv = matView(kf.coarse);
    const ImageViewU8 cvw = matView(cur);
    std::vector<Eigen::Vector2d> shifts;
    std::vector<double> values;
    for (const KfWindow& w : kf.windows) {
      // Full-resolution pixel centre u maps to (u + 0.5) / s - 0.5 in the coarse image.
      const int tx = static_cast<int>(std::lround((w.uv.x() + 0.5) / s - 0.5)) - hc;
      const int ty = static_cast<int>(std::lround((w.uv.y() + 0.5) / s - 0.5)) - hc;
      Template t;
      if (!stereo_detail::cutTemplate(kv, tx, ty, nc, &t) || t.stddev < opt.min_texture_std) continue;
      NccSurface surf;
      if (!stereo_detail::nccSurface(t, cvw, 0, 0, cur.cols, cur.rows, &surf)) continue;
      const IntPeak p = stereo_detail::selectPeak(
          surf, Eigen::Vector2d(tx - surf.x0, ty - surf.y0), GateOptions{0.0, 0.0});
      if (!p.valid || p.value < opt.min_peak) continue;
      Eigen::Vector2d o = Eigen::Vector2d::Zero();
      Eigen::Matrix2d A;
      double val;
      if (!stereo_detail::paraboloidPeak(surf, p.i, p.j, &o, &A, &val)) o.setZero();
      shifts.emplace_back((surf.x0 + p.i + o.x() - tx) * s, (surf.y0 + p.j + o.y() - ty) * s);
      values.push_back(p.value);
    }
    const double tol = 1.5 * s;
    std::size_t best = 0;
    int best_count = 0;
    double best_sum = 0.0;
    for (std::size_t i = 0; i < shifts.size(); ++i) {
      int count = 0;
      double sum = 0.0;
      for (std::size_t j = 0; j < shifts.size(); ++j)
        if ((shifts[j] - shifts[i]).norm() <= tol) {
          ++count;
          sum += values[j];
        }
      if (count > best_count || (count == best_count && sum > best_sum)) {
        best = i;
        best_count = count;
        best_sum = sum;
      }
    }
    if (best_count < 2) return std::nullopt;
    std::vector<double> sx, sy;
    for (const Eigen::Vector2d& d : shifts)
      if ((d - shifts[best]).norm() <= tol) {
        sx.push_back(d.x());
        sy.push_back(d.y());
      }
    return Eigen::Vector2d(median(sx), median(sy));
  }

  ImageViewU8 prepare(const ImageViewU8& in, const UndistortMaps& maps, cv::Mat* work) const {
    if (!remap) return in;
    cv::remap(viewMat(in), *work, maps.map_x, maps.map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar(0));
    return matView(*work);
  }

  void checkImage(const ImageViewU8& img, const char* which) const {
    if (!img.valid())
      throw InvalidArgument(std::string("StereoDownOdometer: ") + which + " image is empty");
    if (img.width != inWidth || img.height != inHeight)
      throw InvalidArgument(std::string("StereoDownOdometer: ") + which + " image is " +
                            std::to_string(img.width) + "x" + std::to_string(img.height) +
                            ", the calibration says " + std::to_string(inWidth) + "x" +
                            std::to_string(inHeight));
  }
  int inWidth = 0, inHeight = 0;

  /// The fast path's step: the direct alignment d of the current frame, accepted.
  void directStep(const stereo_detail::DirectTrackResult& d, double dt, const ImageViewU8& left,
                  const ImageViewU8& right, StereoDownResult* res) {
    const SE3d T_R0_B = T_B_R0.inverse();
    const SE3d T_W_Vprev = T_W_V;
    const SE2d pose2_prev = pose2;
    T_K_V = T_B_R0 * d.T_C_K.inverse() * T_R0_B;
    res->status = TrackingStatus::kTracking;
    res->direct_used = true;
    res->direct_points = d.points_in_view;
    res->direct_inliers = d.inliers;
    res->features_used = d.inliers;
    res->features_rejected = d.points_in_view - d.inliers;
    res->quality = d.points_in_view > 0 ? static_cast<double>(d.inliers) / d.points_in_view : 0.0;
    res->height_m = (T_K_V * T_B_R0).translation().z() - direct_ground_z;
    // Covariance: the twist's, as a left perturbation of T_K_V in the keyframe body frame
    // (adjoint of T_B_R0), to (x, y, theta), then into the previous vehicle frame.
    Eigen::Matrix<double, 6, 6> Ad = Eigen::Matrix<double, 6, 6>::Zero();
    const Eigen::Matrix3d Rb = T_B_R0.rotation();
    Ad.topLeftCorner<3, 3>() = Rb;
    Ad.topRightCorner<3, 3>() = skew(T_B_R0.translation()) * Rb;
    Ad.bottomRightCorner<3, 3>() = Rb;
    const Eigen::Vector3d t = T_K_V.translation();
    Eigen::Matrix<double, 3, 6> Jp;
    Jp << 1, 0, 0, 0, t.z(), -t.y(), 0, 1, 0, -t.z(), 0, t.x(), 0, 0, 0, 0, 0, 1;
    res->step_covariance = intoPreviousFrame(Jp * Ad * d.cov_xi * Ad.transpose() * Jp.transpose(), T_W_Vprev);

    T_W_V = kf.T_W_K * T_K_V;
    pose2 = SE2d::fromSE3(T_W_V);
    res->step = pose2_prev.inverse() * pose2;
    since_mark.add(res->step, pose2);
    res->speed_mps = res->step.translation().norm() / dt;
    const double z_min = last_depth > 0 ? last_depth : opt.min_height_m;
    res->v_max_mps = (1.0 / dt) * z_min * opt.initial_search_radius_px / fx;
    res->near_speed_limit = res->speed_mps > opt.speed_warning_fraction * res->v_max_mps;
    last_step = T_W_Vprev.inverse() * T_W_V;
    last_dt = dt;
    have_velocity = true;

    // Keyframe: the points' rule, and the windows' rule (for the fallback) on all of the
    // keyframe's windows when they are matched.
    if (direct_first_rms <= 0) direct_first_rms = d.rms_grey;
    bool new_kf = !opt.keyframes || directPointsRunOut(res->direct_points) ||
                  d.rms_grey > opt.direct_keyframe_rms_ratio * direct_first_rms;
    if (!new_kf && !kf.windows_pending) {
      std::vector<const Eigen::Vector3d*> p_K;
      for (const KfWindow& w : kf.windows) p_K.push_back(&w.p_K);
      const int stay = windowsStaying(T_K_V * last_step, p_K);
      new_kf = stay < opt.keyframe_min_fraction * static_cast<double>(kf.windows.size()) ||
               stay < opt.min_windows + 1;
    }
    if (new_kf) {
      makeKeyframe(left, right, true, /*lazy_windows=*/true);
      res->keyframe = true;
    }
  }

  /// Median vertical distance between the left camera and the keyframe's ground points (m).
  double heightFromKeyframe() const {
    std::vector<double> h;
    for (const auto& w : kf.windows) h.push_back(T_B_R0.translation().z() - w.p_K.z());
    return median(h);
  }

  StereoDownResult process(const ImageViewU8& left_in, const ImageViewU8* right_in, TimeNs t_ns);
};

StereoDownResult StereoDownOdometer::Impl::process(const ImageViewU8& left_in,
                                                   const ImageViewU8* right_in, TimeNs t_ns) {
  const auto t0 = std::chrono::steady_clock::now();
  checkImage(left_in, is_stereo ? "left" : "mono");
  if (right_in) checkImage(*right_in, "right");
  if (initialized && t_ns <= last_t_ns)
    throw InvalidArgument("StereoDownOdometer: time stamps must increase (" +
                          std::to_string(t_ns) + " after " + std::to_string(last_t_ns) + ")");
  const ImageViewU8 left = prepare(left_in, maps0, &work0);
  const ImageViewU8 right = right_in ? prepare(*right_in, maps1, &work1) : ImageViewU8();

  StereoDownResult res;
  res.frame_index = frame_index++;
  direct_tracked_left = false;
  res.t_ns = t_ns;
  const int n = opt.window_size, half = n / 2;

  auto finish = [&](StereoDownResult& r) {
    r.pose_W_V = pose2;
    r.pose3_W_V = T_W_V;
    r.time_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    last_t_ns = t_ns;
    return r;
  };

  if (!initialized) {
    reset();
    frame_index = 1;
    initialized = true;
    makeKeyframe(left, right, false);
    res.status = TrackingStatus::kInitializing;
    res.keyframe = true;
    res.windows_total = static_cast<int>(kf.windows.size());
    res.height_m = heightFromKeyframe();
    res.step_covariance = Eigen::Matrix3d::Zero();
    if (kf.windows.empty()) res.message = "no textured window in the first frame";
    return finish(res);
  }

  // Time and missing frames.
  const double dt = static_cast<double>(t_ns - last_t_ns) * 1e-9;
  double nominal = dt;
  if (!intervals.empty()) {
    nominal = median(intervals);
  }
  int missing = 0;
  if (!intervals.empty() && dt > opt.missing_frame_ratio * nominal)
    missing = std::max(0, static_cast<int>(std::lround(dt / nominal)) - 1);
  res.frames_skipped = missing;
  if (missing == 0) {
    intervals.push_back(dt);
    if (intervals.size() > 9) intervals.erase(intervals.begin());
  }

  // Prediction.
  const bool predicted = opt.predict_motion && have_velocity && last_dt > 0;
  const SE3d step_pred = predicted ? scaleMotion(last_step, dt / last_dt) : SE3d();
  const SE3d T_K_Vpred = T_K_V * step_pred;
  const double growth = 1.0 + opt.missing_frame_search_growth * missing;
  int radius = static_cast<int>(std::lround(
      (predicted ? opt.search_radius_px : opt.initial_search_radius_px) * growth));
  radius = std::min(radius, 256);
  res.search_radius_px = radius;
  res.windows_total = static_cast<int>(kf.windows.size());  // 0 while they are pending

  // Fast path: with a prediction, the direct alignment from it alone.
  if (predicted && directOn() && opt.direct_fast_path && direct.size() > 0) {
    const stereo_detail::DirectTrackResult d =
        direct.track(left, T_B_R0.inverse() * T_K_Vpred.inverse() * T_B_R0, dopt);
    direct_tracked_left = true;
    if (d.ok) {
      directStep(d, dt, left, right, &res);
      return finish(res);
    }
  }

  // The windows: matched now if the keyframe was taken on the fast path.
  ensureWindows();
  res.windows_total = static_cast<int>(kf.windows.size());
  const GateOptions gate{opt.gate_range, opt.gate_distance_weight};
  const SE3d T_R0_B = T_B_R0.inverse();
  std::vector<Eigen::Vector3d> pk, pv;
  std::vector<int> widx;
  std::vector<Eigen::Matrix2d> covs;
  std::vector<Eigen::Matrix3d> infos;  // information of each window's 3D point pair (1/m^2)
  res.windows.reserve(kf.windows.size());
  // Pass 1: the temporal NCC surface of every window around its expected position.
  const std::size_t nw = kf.windows.size();
  std::vector<NccSurface> surf(nw);
  std::vector<IntPeak> peaks(nw);
  std::vector<char> found(nw, 0), visible(nw, 0), surf_ok(nw, 0);
  std::vector<Eigen::Vector2d> uv_preds(nw), expected_uvs(nw);
  std::vector<double> depth_preds(nw);
  // The peak of window wi's surface (already computed) under gate g.
  auto pick = [&](std::size_t wi, const GateOptions& g) {
    if (!surf_ok[wi]) return false;
    const NccSurface& s = surf[wi];
    const Eigen::Vector2d e(expected_uvs[wi].x() - half - s.x0, expected_uvs[wi].y() - half - s.y0);
    peaks[wi] = stereo_detail::selectPeak(s, e, g);
    return peaks[wi].valid;
  };
  auto searchAt = [&](std::size_t wi, const Eigen::Vector2d& centre, int r, const GateOptions& g) {
    const int cx0 = static_cast<int>(std::lround(centre.x())) - half;
    const int cy0 = static_cast<int>(std::lround(centre.y())) - half;
    surf_ok[wi] = stereo_detail::nccSurface(kf.windows[wi].tpl, left, cx0 - r, cy0 - r, 2 * r + 1, 2 * r + 1, &surf[wi]);
    return pick(wi, g);
  };
  auto search = [&](std::size_t wi, int r, const GateOptions& g) { return searchAt(wi, uv_preds[wi], r, g); };
  // Coarse-to-fine (no prediction): the windows' half-resolution surfaces over the search
  // area (computed once; the consensus below picks on them again), each peak then searched
  // at full resolution within +-initial_fine_radius_px.
  const bool c2f = opt.predict_motion && !predicted && opt.initial_coarse_to_fine && !kf.half.empty() &&
                   radius >= 2 * opt.initial_fine_radius_px;
  const cv::Mat cur_half = c2f ? halfImage(left) : cv::Mat();
  const ImageViewU8 cur_half_view = c2f ? matView(cur_half) : ImageViewU8();
  std::vector<NccSurface> csurf(c2f ? nw : 0);
  std::vector<int> ctpl_x(c2f ? nw : 0), ctpl_y(c2f ? nw : 0);
  std::vector<char> csurf_ok(c2f ? nw : 0, 0);
  const auto toHalf = [](double u) { return (u + 0.5) * 0.5 - 0.5; };
  const int nc = (n / 2) | 1, hc = nc / 2;  // the half-resolution window (odd) and its half
  // The coarse surface of window wi over +-r (full-resolution px) around its prediction.
  auto coarseSurface = [&](std::size_t wi, int r) {
    const int rc = (r + 1) / 2;
    const KfWindow& w = kf.windows[wi];
    ctpl_x[wi] = static_cast<int>(std::lround(toHalf(w.uv.x()))) - hc;
    ctpl_y[wi] = static_cast<int>(std::lround(toHalf(w.uv.y()))) - hc;
    Template t;
    if (!stereo_detail::cutTemplate(matView(kf.half), ctpl_x[wi], ctpl_y[wi], nc, &t) ||
        t.stddev < opt.min_texture_std)
      return false;
    const int px = static_cast<int>(std::lround(toHalf(uv_preds[wi].x()))) - hc;
    const int py = static_cast<int>(std::lround(toHalf(uv_preds[wi].y()))) - hc;
    return stereo_detail::nccSurface(t, cur_half_view, px - rc, py - rc, 2 * rc + 1, 2 * rc + 1, &csurf[wi]);
  };
  // The coarse peak under gate g (distances in full-resolution px), refined at full resolution;
  // false when the coarse surface has no peak (then the caller searches at full resolution).
  auto pickCoarseToFine = [&](std::size_t wi, const GateOptions& g, bool* done) {
    *done = false;
    const NccSurface& cs = csurf[wi];
    const Eigen::Vector2d e(toHalf(expected_uvs[wi].x()) - hc - cs.x0, toHalf(expected_uvs[wi].y()) - hc - cs.y0);
    const IntPeak cp = stereo_detail::selectPeak(cs, e, GateOptions{g.range, 2.0 * g.distance_weight});
    if (!cp.valid || cp.value < opt.min_peak || cp.at_border) return false;
    Eigen::Vector2d o;
    Eigen::Matrix2d A;
    double val;
    if (!stereo_detail::paraboloidPeak(cs, cp.i, cp.j, &o, &A, &val)) o.setZero();
    const Eigen::Vector2d shift(2.0 * (cs.x0 + cp.i + o.x() - ctpl_x[wi]), 2.0 * (cs.y0 + cp.j + o.y() - ctpl_y[wi]));
    const bool ok = searchAt(wi, kf.windows[wi].uv + shift, opt.initial_fine_radius_px, g);
    if (!ok || peaks[wi].at_border) return false;
    *done = true;
    return true;
  };
  // Without a prediction, the coarse search (if enabled) gives one shift for all windows.
  const std::optional<Eigen::Vector2d> coarse_shift =
      opt.predict_motion && !predicted && opt.coarse_search_scale > 1 ? coarseShift(left)
                                                                      : std::nullopt;
  for (std::size_t wi = 0; wi < nw; ++wi) {
    const KfWindow& w = kf.windows[wi];
    uv_preds[wi] = w.uv;
    depth_preds[wi] = w.depth;
    if (predicted) {
      const Eigen::Vector3d p_R0 = T_R0_B * (T_K_Vpred.inverse() * w.p_K);
      if (!(p_R0.z() > 1e-6)) continue;
      uv_preds[wi] = Eigen::Vector2d(fx * p_R0.x() / p_R0.z() + cx, fy * p_R0.y() / p_R0.z() + cy);
      depth_preds[wi] = p_R0.z();
    } else if (coarse_shift) {
      uv_preds[wi] = w.uv + *coarse_shift;
    }
    visible[wi] = 1;
    expected_uvs[wi] = opt.predict_motion ? uv_preds[wi] : w.uv + last_shift;
    bool done = false;
    if (c2f) {
      csurf_ok[wi] = coarseSurface(wi, radius);
      if (csurf_ok[wi]) found[wi] = pickCoarseToFine(wi, gate, &done);
    }
    if (!done) found[wi] = search(wi, radius, gate);
    const bool clipped = surf[wi].w < 2 * radius + 1 || surf[wi].h < 2 * radius + 1;
    if (found[wi] && peaks[wi].at_border && predicted && !clipped) {
      // The motion may have left the predicted area: search as if nothing were known.
      const int r2 = std::max(radius, static_cast<int>(opt.initial_search_radius_px * growth));
      if (r2 > radius) found[wi] = search(wi, r2, gate);
    }
  }
  // Default preset without a prediction (first step, after a loss): the windows agree on a
  // shift. The median shift of the unambiguous peaks (second peak < 0.9 of the first) becomes
  // the expected match of the gate, so that repetitive texture picks the consistent peak.
  if (opt.predict_motion && !predicted) {
    std::vector<double> sx, sy;
    for (std::size_t wi = 0; wi < nw; ++wi)
      if (found[wi] && peaks[wi].value >= opt.min_peak && peaks[wi].second < 0.9 * peaks[wi].value) {
        sx.push_back(surf[wi].x0 + peaks[wi].i + half - kf.windows[wi].uv.x());
        sy.push_back(surf[wi].y0 + peaks[wi].j + half - kf.windows[wi].uv.y());
      }
    if (sx.size() >= 2) {
      const Eigen::Vector2d consensus(median(sx), median(sy));
      const GateOptions strong{std::max(opt.gate_range, 0.2), std::max(opt.gate_distance_weight, 0.05)};
      for (std::size_t wi = 0; wi < nw; ++wi) {
        if (!visible[wi]) continue;
        expected_uvs[wi] = kf.windows[wi].uv + consensus;
        if (!c2f) {
          found[wi] = pick(wi, strong);  // the same search areas: their surfaces picked again
          continue;
        }
        // Coarse-to-fine: at full resolution around the consensus (+-2 fine radii), else
        // from the coarse surface again, else over the whole area.
        found[wi] = searchAt(wi, expected_uvs[wi], 2 * opt.initial_fine_radius_px + 2, strong);
        if (found[wi] && !peaks[wi].at_border) continue;
        bool done = false;
        if (csurf_ok[wi]) found[wi] = pickCoarseToFine(wi, strong, &done);
        if (!done) found[wi] = search(wi, radius, strong);
      }
    }
  }
  for (std::size_t wi = 0; wi < nw; ++wi) {
    if (!visible[wi]) continue;
    const KfWindow& w = kf.windows[wi];
    const double depth_pred = depth_preds[wi];
    const NccSurface& s = surf[wi];
    const IntPeak& p = peaks[wi];
    StereoDownWindow out;
    out.uv_ref = w.uv;
    if (!found[wi] || p.value < opt.min_peak || p.at_border) {
      out.peak = found[wi] ? p.value : 0.0;
      res.windows.push_back(out);
      continue;
    }
    Eigen::Vector2d o;
    Eigen::Matrix2d A;
    double val;
    const bool para = stereo_detail::paraboloidPeak(s, p.i, p.j, &o, &A, &val);
    Eigen::Vector2d pos(s.x0 + p.i + o.x(), s.y0 + p.j + o.y());
    if (opt.refine_iterations > 0) {
      Eigen::Vector2d r = pos;
      if (stereo_detail::refineTranslation(w.tpl, left, &r, opt.refine_iterations) &&
          (r - pos).norm() < 1.0)
        pos = r;
    }
    out.uv = pos + Eigen::Vector2d(half, half);
    out.peak = p.value;
    out.peak_ratio = p.second > 0 ? p.second / p.value : 0.0;
    // Shift covariance from the peak's curvature: 2 (1 - rho) / N * A^-1 (px^2).
    Eigen::Matrix2d cov_px = Eigen::Matrix2d::Identity() * 0.25;
    if (para && A.determinant() > 1e-12)
      cov_px = 2.0 * std::max(1.0 - val, 1e-3) / (static_cast<double>(n) * n) * A.inverse();

    Eigen::Vector3d p_V;
    if (!opt.estimate_heading) {
      // Seed: eq. 4 with the window's keyframe height.
      out.depth_m = w.depth;
      out.disparity_px = w.disparity;
      out.disparity_y_px = w.disparity_y;
      const Eigen::Vector3d d_R0(-(out.uv.x() - w.uv.x()) * w.depth / fx,
                                 -(out.uv.y() - w.uv.y()) * w.depth / fy, 0.0);
      p_V = w.p_K - T_B_R0.rotation() * d_R0;  // the point seen from the moved camera
    } else if (is_stereo) {
      Template cur;
      const int tx = static_cast<int>(std::lround(pos.x())), ty = static_cast<int>(std::lround(pos.y()));
      if (!stereo_detail::cutTemplate(left, tx, ty, n, &cur) || cur.stddev < opt.min_texture_std) {
        res.windows.push_back(out);
        continue;
      }
      const double d_pred = fx * baseline / depth_pred;
      StereoMatch m = matchStereo(cur, left, right, d_pred, opt.disparity_search_radius_px, d_pred);
      if (!m.ok) m = matchStereo(cur, left, right, 0.0, 0, d_pred);
      if (!m.ok) {
        res.windows.push_back(out);
        continue;
      }
      out.disparity_px = m.d;
      out.disparity_y_px = m.dy;
      out.depth_m = fx * baseline / m.d;
      p_V = T_B_R0 * (out.depth_m * rayR0(out.uv));
    } else {
      const auto g = monoPoint(out.uv, &out.depth_m);
      if (!g) {
        res.windows.push_back(out);
        continue;
      }
      p_V = *g;
    }
    const double scale = out.depth_m;
    Eigen::Matrix2d J;
    J << scale / fx, 0, 0, scale / fy;
    const Eigen::Matrix2d M = T_B_R0.rotation().topLeftCorner<2, 2>();
    covs.push_back(M * J * cov_px * J.transpose() * M.transpose());
    if (is_stereo && opt.estimate_heading) {
      // Point covariance from sigma_px in the position and in the disparity of both frames:
      // P = z (x_n, y_n, 1), dP = (z / f) du + (z / d) dd (x_n, y_n, 1).
      auto pointCov = [&](const Eigen::Vector2d& uv, double z, double d) {
        const Eigen::Vector3d v = rayR0(uv);
        Eigen::Matrix3d c = Eigen::Vector3d(1, 1, 0).asDiagonal();
        c *= (z / fx) * (z / fx);
        c += (z / d) * (z / d) * v * v.transpose();
        return Eigen::Matrix3d(T_B_R0.rotation() * c * T_B_R0.rotation().transpose() * kSigmaPx * kSigmaPx);
      };
      const Eigen::Matrix3d R_KV = T_K_Vpred.rotation();
      const Eigen::Matrix3d C = pointCov(w.uv, w.depth, w.disparity) +
                                R_KV * pointCov(out.uv, out.depth_m, out.disparity_px) * R_KV.transpose();
      infos.push_back(C.inverse());
    } else {
      infos.push_back(Eigen::Matrix3d::Identity());
    }
    pk.push_back(w.p_K);
    pv.push_back(p_V);
    widx.push_back(static_cast<int>(res.windows.size()));
    res.windows.push_back(out);
  }

  // Robust fit over the matched windows.
  std::vector<int> in(pk.size());
  for (std::size_t i = 0; i < in.size(); ++i) in[i] = static_cast<int>(i);
  SE3d T_fit;
  bool ok = static_cast<int>(in.size()) >= opt.min_windows && !in.empty();
  const double dtheta_ext = ext_heading - kf.ext_heading;
  auto fit = [&](const std::vector<int>& idx) -> SE3d {
    if (!opt.estimate_heading) {
      const Eigen::Matrix3d R = SE3d::fromYaw(dtheta_ext).rotation();
      Eigen::Vector3d t = Eigen::Vector3d::Zero();
      for (int i : idx) t += pk[static_cast<std::size_t>(i)] - R * pv[static_cast<std::size_t>(i)];
      t /= static_cast<double>(idx.size());
      t.z() = 0.0;
      return SE3d(R, t);
    }
    if (is_stereo && idx.size() >= 2) {
      // Start from the predicted rotation and the mean translation it implies.
      const Eigen::Matrix3d R = T_K_Vpred.rotation();
      Eigen::Vector3d t = Eigen::Vector3d::Zero();
      for (int i : idx) t += pk[static_cast<std::size_t>(i)] - R * pv[static_cast<std::size_t>(i)];
      t /= static_cast<double>(idx.size());
      return weightedRigidFit(pk, pv, infos, idx, SE3d(R, t), T_K_Vpred);
    }
    return procrustes2(pk, pv, idx).toSE3();
  };
  // Mono: the yaw from the windows' directions alone, whatever their heights (depthFreeYaw);
  // the planar fit below only when that finds too few windows.
  bool depth_free = false;
  if (!is_stereo && opt.estimate_heading && opt.mono_depth_free_yaw && static_cast<int>(pk.size()) >= opt.min_windows) {
    std::vector<Eigen::Vector3d> rk, rv;
    std::vector<int> map;
    for (std::size_t i = 0; i < pk.size(); ++i) {
      const StereoDownWindow& w = res.windows[static_cast<std::size_t>(widx[i])];
      const Eigen::Vector3d a = T_B_R0.rotation() * rayR0(w.uv_ref), b = T_B_R0.rotation() * rayR0(w.uv);
      if (!(a.z() < -1e-6 && b.z() < -1e-6)) continue;
      rk.push_back(a / -a.z());
      rv.push_back(b / -b.z());
      map.push_back(static_cast<int>(i));
    }
    const DepthFreeFit dfit = depthFreeYaw(rk, rv, T_B_R0.translation(), fx,
                                           SE2d::fromSE3(T_K_Vpred).theta(), opt.min_windows);
    if (dfit.ok) {
      T_fit = SE2d(dfit.t.x(), dfit.t.y(), dfit.psi).toSE3();
      in.clear();
      for (int k : dfit.inliers) in.push_back(map[static_cast<std::size_t>(k)]);
      ok = true;
      depth_free = true;
    }
  }
  if (ok && !depth_free && opt.estimate_heading && in.size() >= 3) {
    // Initial inliers: the windows whose horizontal translation p_K - R_pred p_V lies within
    // outlier_threshold_m of the median (robust to nearly half the windows being wrong).
    const Eigen::Matrix3d R = T_K_Vpred.rotation();
    std::vector<double> tx, ty;
    for (std::size_t i = 0; i < pk.size(); ++i) {
      const Eigen::Vector3d t = pk[i] - R * pv[i];
      tx.push_back(t.x());
      ty.push_back(t.y());
    }
    const Eigen::Vector2d tm(median(tx), median(ty));
    std::vector<int> first;
    for (std::size_t i = 0; i < pk.size(); ++i)
      if ((Eigen::Vector2d(tx[i], ty[i]) - tm).norm() <= opt.outlier_threshold_m)
        first.push_back(static_cast<int>(i));
    if (static_cast<int>(first.size()) >= opt.min_windows) in = first;
  }
  if (ok && !depth_free) {
    for (int iter = 0; iter < 4; ++iter) {
      T_fit = fit(in);
      // Residuals: stereo, normalised by each window's covariance (sigma_px units); planar,
      // the horizontal distance (m).
      const bool normalised = is_stereo && opt.estimate_heading;
      std::vector<double> r(pk.size());
      for (std::size_t i = 0; i < pk.size(); ++i) {
        Eigen::Vector3d e = pk[i] - T_fit * pv[i];
        if (normalised) {
          r[i] = std::sqrt(e.dot(infos[i] * e));
        } else {
          e.z() = 0.0;
          r[i] = e.norm();
        }
      }
      std::vector<double> rin;
      for (int i : in) rin.push_back(r[static_cast<std::size_t>(i)]);
      const double thr =
          normalised ? std::max(opt.outlier_threshold_sigma, 3.0 * median(rin))
                     : std::min(opt.outlier_threshold_m,
                                std::max(4.0 * 1.4826 * median(rin), 0.25 * opt.outlier_threshold_m));
      std::vector<int> next;
      for (std::size_t i = 0; i < pk.size(); ++i)
        if (r[i] <= thr) next.push_back(static_cast<int>(i));
      if (static_cast<int>(next.size()) < opt.min_windows || next.empty()) {
        ok = false;
        break;
      }
      if (next == in) break;
      in = next;
    }
  }
  if (ok && !depth_free) T_fit = fit(in);
  if (ok && directOn() && direct.size() > 0) {
    const SE3d T_C_K0 = T_R0_B * T_fit.inverse() * T_B_R0;
    const stereo_detail::DirectTrackResult d = direct.track(left, T_C_K0, dopt);
    direct_tracked_left = true;
    res.direct_points = d.points_in_view;
    res.direct_inliers = d.inliers;
    if (d.ok) {
      T_fit = T_B_R0 * d.T_C_K.inverse() * T_R0_B;
      res.direct_used = true;
    }
  }

  double peak_sum = 0, ratio_sum = 0, dx_sum = 0, dy_sum = 0;
  Eigen::Vector2d shift_sum = Eigen::Vector2d::Zero();
  std::vector<double> heights;
  double z_min = opt.min_height_m;
  if (ok) {
    z_min = 1e300;
    for (int i : in) {
      StereoDownWindow& w = res.windows[static_cast<std::size_t>(widx[static_cast<std::size_t>(i)])];
      w.used = true;
      peak_sum += w.peak;
      ratio_sum += w.peak_ratio;
      dx_sum += w.disparity_px;
      dy_sum += w.disparity_y_px;
      shift_sum += w.uv - w.uv_ref;
      heights.push_back(T_B_R0.translation().z() - pv[static_cast<std::size_t>(i)].z());
      z_min = std::min(z_min, w.depth_m);
    }
    const double k = static_cast<double>(in.size());
    res.windows_used = static_cast<int>(in.size());
    res.peak_height = peak_sum / k;
    res.peak_ratio = ratio_sum / k;
    res.disparity_x_px = dx_sum / k;
    res.disparity_y_px = dy_sum / k;
    res.shift_px = shift_sum / k;
    res.height_m = median(heights);
  }
  res.features_used = res.windows_used;
  res.features_rejected = res.windows_total - res.windows_used;

  const SE3d T_W_Vprev = T_W_V;
  const SE2d pose2_prev = pose2;
  if (ok) {
    T_K_V = T_fit;
    res.status = TrackingStatus::kTracking;
    // Covariance of (x, y, theta) of T_K_V from the windows' covariances (2D linearisation).
    Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
    const Eigen::Matrix2d R2 = SE2d::fromSE3(T_K_V).rotation();
    for (int i : in) {
      const Eigen::Vector2d q = R2 * pv[static_cast<std::size_t>(i)].head<2>();
      Eigen::Matrix<double, 2, 3> Jr;
      Jr << 1, 0, -q.y(), 0, 1, q.x();
      const Eigen::Matrix2d W = covs[static_cast<std::size_t>(i)].inverse();
      info += Jr.transpose() * W * Jr;
    }
    if (!opt.estimate_heading) info(2, 2) += 1e-6;  // heading not measured
    Eigen::Matrix3d cov = info.inverse();
    if (!opt.estimate_heading) cov(2, 2) = 1e6;
    res.step_covariance = intoPreviousFrame(cov, T_W_Vprev);
    res.quality = res.peak_height * res.windows_used / std::max(1, res.windows_total);
  } else {
    T_K_V = T_K_Vpred;  // carried forward by the prediction
    res.status = TrackingStatus::kLost;
    std::ostringstream msg;
    msg << "tracking lost: " << pk.size() << " of " << kf.windows.size()
        << " windows matched (min_windows " << opt.min_windows << ")";
    if (kf.windows.empty()) msg << "; no textured window in the reference";
    msg << (predicted ? "; pose carried forward by the last motion" : "; pose kept");
    res.message = msg.str();
  }
  T_W_V = kf.T_W_K * T_K_V;
  if (!is_stereo || !opt.estimate_heading) {  // planar: keep the pose on the ground
    T_W_V = SE2d::fromSE3(T_W_V).toSE3();
    T_K_V = kf.T_W_K.inverse() * T_W_V;
  }
  pose2 = SE2d::fromSE3(T_W_V);
  res.step = pose2_prev.inverse() * pose2;
  since_mark.add(res.step, pose2);
  res.speed_mps = res.step.translation().norm() / dt;
  const double d_max = opt.predict_motion ? opt.initial_search_radius_px : radius;
  if (!std::isfinite(z_min) || z_min > 1e299) z_min = opt.min_height_m;
  res.v_max_mps = (1.0 / dt) * z_min * d_max / fx;
  res.near_speed_limit = res.speed_mps > opt.speed_warning_fraction * res.v_max_mps;
  res.used_external_heading = !opt.estimate_heading;

  if (ok) {
    last_step = T_W_Vprev.inverse() * T_W_V;
    last_dt = dt;
    have_velocity = true;
    last_shift = res.shift_px;
    if (!heights.empty()) {
      std::vector<double> depths;
      for (const auto& w : res.windows)
        if (w.used) depths.push_back(w.depth_m);
      last_depth = median(depths);
    }
  } else {
    have_velocity = have_velocity && predicted;
  }

  // Keyframe decision.
  bool new_kf = !opt.keyframes || !ok;
  if (!new_kf) {
    std::vector<const Eigen::Vector3d*> p_K;
    for (int i : in) p_K.push_back(&pk[static_cast<std::size_t>(i)]);
    const int stay = windowsStaying(T_K_V * last_step, p_K);
    new_kf = stay < opt.keyframe_min_fraction * static_cast<double>(kf.windows.size()) ||
             stay < opt.min_windows + 1 || res.peak_height < opt.keyframe_min_peak ||
             directPointsRunOut(res.direct_points);
  }
  if (new_kf) {
    makeKeyframe(left, right, ok && 2 * res.windows_used >= res.windows_total);
    res.keyframe = true;
    if (!ok) last_shift.setZero();
  }
  return finish(res);
}

// ---- public ----

StereoDownOdometer::StereoDownOdometer(const StereoRig& rig, const StereoDownOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.opt = options;
  m.validateOptions();
  std::string why;
  if (!rig.isValid(&why)) throw InvalidArgument("StereoDownOdometer: invalid rig: " + why);
  m.is_stereo = true;
  m.checkGround(rig.T_B_S0, "the left camera");
  m.checkGround(rig.T_B_S1, "the right camera");
  m.inWidth = rig.cam0.width;
  m.inHeight = rig.cam0.height;
  if (rig.cam1.width != rig.cam0.width || rig.cam1.height != rig.cam0.height)
    throw InvalidArgument("StereoDownOdometer: the two cameras have different image sizes");
  const bool ideal = rig.isRectified() && rig.cam0.model == DistortionModel::kNone &&
                     rig.cam1.model == DistortionModel::kNone && rig.cam0.fx == rig.cam1.fx &&
                     rig.cam0.fy == rig.cam1.fy && rig.cam0.cy == rig.cam1.cy &&
                     rig.T_S0_S1().translation().x() > 0;
  if (ideal) {
    m.width = rig.cam0.width;
    m.height = rig.cam0.height;
    m.fx = rig.cam0.fx;
    m.fy = rig.cam0.fy;
    m.cx = rig.cam0.cx;
    m.cy = rig.cam0.cy;
    m.cx1 = rig.cam1.cx;
    m.baseline = rig.baseline();
    m.T_B_R0 = rig.T_B_S0;
  } else {
    StereoRectifyOptions ro;
    ro.alpha = 0.0;
    const StereoRectification rect = rectifyStereo(rig, ro);
    if (rect.vertical)
      throw InvalidArgument(
          "StereoDownOdometer: the baseline runs along the image columns; the odometer needs it "
          "along the rows of the left camera");
    if (!(rect.P1(0, 3) < 0))
      throw InvalidArgument("StereoDownOdometer: cam1 must be the right camera (t_S0_S1.x > 0)");
    m.remap = true;
    m.maps0 = rect.maps0;
    m.maps1 = rect.maps1;
    m.width = rect.rect0.width;
    m.height = rect.rect0.height;
    m.fx = rect.rect0.fx;
    m.fy = rect.rect0.fy;
    m.cx = rect.rect0.cx;
    m.cy = rect.rect0.cy;
    m.cx1 = rect.rect1.cx;
    m.baseline = rect.baseline;
    m.T_B_R0 = rig.T_B_S0 * SE3d(Eigen::Matrix3d(rect.R_R0_S0.transpose()), Eigen::Vector3d::Zero());
  }
  if (m.width < m.opt.window_size + 4 || m.height < m.opt.window_size + 4)
    throw InvalidArgument("StereoDownOdometer: image smaller than the window");
  m.dopt.cell_px = m.opt.direct_cell_px;
  m.dopt.stereo_window = m.opt.direct_stereo_window;
  m.dopt.min_gradient = m.opt.direct_min_gradient;
  m.dopt.highpass_sigma = m.opt.direct_highpass_sigma;
  m.dgeom = {m.fx, m.fy, m.cx, m.cy, m.cx1, m.baseline};
  m.reset();
}

StereoDownOdometer::StereoDownOdometer(const Camera& camera, const SE3d& T_BS,
                                       const StereoDownOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.opt = options;
  m.validateOptions();
  std::string why;
  if (!camera.isValid(&why)) throw InvalidArgument("StereoDownOdometer: invalid camera: " + why);
  m.checkGround(T_BS, "the camera");
  m.is_stereo = false;
  m.inWidth = m.width = camera.width;
  m.inHeight = m.height = camera.height;
  m.fx = camera.fx;
  m.fy = camera.fy;
  m.cx = m.cx1 = camera.cx;
  m.cy = camera.cy;
  m.T_B_R0 = T_BS;
  if (camera.model != DistortionModel::kNone) {
    m.remap = true;
    m.maps0 = computeUndistortMaps(camera);
  }
  if (m.width < m.opt.window_size + 4 || m.height < m.opt.window_size + 4)
    throw InvalidArgument("StereoDownOdometer: image smaller than the window");
  m.reset();
}

StereoDownOdometer::~StereoDownOdometer() = default;
StereoDownOdometer::StereoDownOdometer(StereoDownOdometer&&) noexcept = default;
StereoDownOdometer& StereoDownOdometer::operator=(StereoDownOdometer&&) noexcept = default;

bool StereoDownOdometer::stereo() const { return impl_->is_stereo; }

StereoDownResult StereoDownOdometer::process(const ImageViewU8& left, const ImageViewU8& right,
                                             TimeNs t_ns) {
  AGRIVO_CHECK(impl_->is_stereo, "StereoDownOdometer: a stereo pair given to a mono odometer");
  return impl_->process(left, &right, t_ns);
}

StereoDownResult StereoDownOdometer::process(const ImageViewU8& image, TimeNs t_ns) {
  AGRIVO_CHECK(!impl_->is_stereo, "StereoDownOdometer: one image given to a stereo odometer");
  return impl_->process(image, nullptr, t_ns);
}

void StereoDownOdometer::reset() { impl_->reset(); }
void StereoDownOdometer::mark() { impl_->since_mark.mark(impl_->pose2); }
const MotionSinceMark& StereoDownOdometer::sinceMark() const { return impl_->since_mark; }
const StereoDownOptions& StereoDownOdometer::options() const { return impl_->opt; }
void StereoDownOdometer::setExternalHeading(double theta_rad) { impl_->ext_heading = theta_rad; }

}  // namespace agrivo
