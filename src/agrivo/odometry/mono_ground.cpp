#include "agrivo/odometry/mono_ground.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <vector>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/odometry/mono_bev.h"
#include "agrivo/odometry/mono_patch.h"

namespace agrivo {

std::string toString(MonoGroundMethod method) {
  switch (method) {
    case MonoGroundMethod::kSeed: return "seed";
    case MonoGroundMethod::kKeyframe: return "keyframe";
  }
  return "unknown";
}

MonoGroundOptions MonoGroundOptions::seedPreset() {
  MonoGroundOptions o;
  o.method = MonoGroundMethod::kSeed;
  o.estimate_attitude = false;
  o.predict_motion = false;
  return o;
}

MonoGroundOptions MonoGroundOptions::defaultPreset() { return MonoGroundOptions{}; }

bool MonoGroundOptions::isValid(std::string* why) const {
  auto bad = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  auto finite = [](double v) { return std::isfinite(v); };
  if (method != MonoGroundMethod::kSeed && method != MonoGroundMethod::kKeyframe)
    return bad("method: unknown value");
  if (seed_box_width_px < 7 || seed_box_height_px < 7)
    return bad("seed_box_width_px / seed_box_height_px must be at least 7");
  if (!finite(seed_box_row_px) || !finite(seed_box_col_px))
    return bad("seed_box_row_px / seed_box_col_px must be finite");
  if (seed_features < 2 || seed_features > 64) return bad("seed_features must be in [2, 64]");
  if (seed_patch_px < 3 || seed_patch_px % 2 == 0 || seed_patch_px > 31)
    return bad("seed_patch_px must be odd, in [3, 31]");
  if (seed_search_px <= seed_patch_px || seed_search_px % 2 == 0 || seed_search_px > 101)
    return bad("seed_search_px must be odd, larger than seed_patch_px, at most 101");
  if (!(seed_distance_change_m > 0.0) || !finite(seed_distance_change_m))
    return bad("seed_distance_change_m must be positive");
  if (!(seed_window_sigma_px >= 0.0) || !finite(seed_window_sigma_px))
    return bad("seed_window_sigma_px must be >= 0");
  if (!(seed_corner_quality > 0.0 && seed_corner_quality < 1.0))
    return bad("seed_corner_quality must be in (0, 1)");
  if (!(seed_min_distance_px >= 1.0) || !finite(seed_min_distance_px))
    return bad("seed_min_distance_px must be >= 1");
  if (grid_cols < 1 || grid_rows < 1 || grid_cols * grid_rows > 4096)
    return bad("grid_cols x grid_rows must be in [1, 4096]");
  if (dense_grid_factor < 1 || dense_grid_factor > 8) return bad("dense_grid_factor must be in [1, 8]");
  if (!(dense_below_inlier_fraction >= 0.0 && dense_below_inlier_fraction <= 1.0))
    return bad("dense_below_inlier_fraction must be in [0, 1]");
  if (!(max_ground_range_m > 0.0) || !finite(max_ground_range_m))
    return bad("max_ground_range_m must be positive");
  if (border_px < 0 || border_px > 100) return bad("border_px must be in [0, 100]");
  if (!(min_corner_response >= 0.0) || !finite(min_corner_response))
    return bad("min_corner_response must be >= 0");
  if (patch_px < 3 || patch_px % 2 == 0 || patch_px > 31)
    return bad("patch_px must be odd, in [3, 31]");
  if (klt_iterations < 1 || klt_iterations > 100) return bad("klt_iterations must be in [1, 100]");
  if (!(klt_epsilon_px > 0.0) || !finite(klt_epsilon_px)) return bad("klt_epsilon_px must be positive");
  if (!(klt_max_residual > 0.0) || !finite(klt_max_residual))
    return bad("klt_max_residual must be positive");
  if (ransac_iterations < 1 || ransac_iterations > 100000)
    return bad("ransac_iterations must be in [1, 100000]");
  if (!(ransac_threshold_px > 0.0) || !finite(ransac_threshold_px))
    return bad("ransac_threshold_px must be positive");
  if (!(inlier_threshold_px > 0.0) || !finite(inlier_threshold_px))
    return bad("inlier_threshold_px must be positive");
  if (!(ransac_threshold_sigma > 0.0) || !finite(ransac_threshold_sigma))
    return bad("ransac_threshold_sigma must be positive");
  if (!(inlier_threshold_sigma > 0.0) || !finite(inlier_threshold_sigma))
    return bad("inlier_threshold_sigma must be positive");
  if (!(tracking_noise_floor_px > 0.0) || !finite(tracking_noise_floor_px))
    return bad("tracking_noise_floor_px must be positive");
  if (!(below_plane_margin_m >= 0.0) || !finite(below_plane_margin_m))
    return bad("below_plane_margin_m must be >= 0");
  if (fit_iterations < 1 || fit_iterations > 100) return bad("fit_iterations must be in [1, 100]");
  if (!(attitude_prior_rad > 0.0) || !finite(attitude_prior_rad))
    return bad("attitude_prior_rad must be positive");
  if (min_inliers < 2) return bad("min_inliers must be at least 2");
  if (bev_below_features < 0) return bad("bev_below_features must be >= 0");
  if (!(bev_resolution_m > 0.0) || !finite(bev_resolution_m)) return bad("bev_resolution_m must be positive");
  if (!(bev_length_m >= 20 * bev_resolution_m) || !finite(bev_length_m) || bev_length_m / bev_resolution_m > 1000)
    return bad("bev_length_m must be 20 to 1000 bird's-eye pixels");
  if (!(bev_width_m >= 20 * bev_resolution_m) || !finite(bev_width_m) || bev_width_m / bev_resolution_m > 1000)
    return bad("bev_width_m must be 20 to 1000 bird's-eye pixels");
  if (!(bev_highpass_m >= 3 * bev_resolution_m) || !finite(bev_highpass_m))
    return bad("bev_highpass_m must be at least 3 bird's-eye pixels");
  if (!(bev_prefilter_sigma_px >= 0.0 && bev_prefilter_sigma_px <= 10.0))
    return bad("bev_prefilter_sigma_px must be in [0, 10]");
  if (!(bev_keep_fraction > 0.0 && bev_keep_fraction <= 1.0))
    return bad("bev_keep_fraction must be in (0, 1]");
  if (bev_iterations < 1 || bev_iterations > 100) return bad("bev_iterations must be in [1, 100]");
  if (!(bev_keyframe_distance_m > 0.0) || !finite(bev_keyframe_distance_m))
    return bad("bev_keyframe_distance_m must be positive");
  if (!(bev_keyframe_angle_rad > 0.0) || !finite(bev_keyframe_angle_rad))
    return bad("bev_keyframe_angle_rad must be positive");
  if (bev_corner_check_keyframes < 1) return bad("bev_corner_check_keyframes must be >= 1");
  if (!(keyframe_min_fraction >= 0.0 && keyframe_min_fraction <= 1.0))
    return bad("keyframe_min_fraction must be in [0, 1]");
  if (keyframe_min_inliers < min_inliers)
    return bad("keyframe_min_inliers must be at least min_inliers");
  if (!(max_speed_mps > 0.0) || !finite(max_speed_mps)) return bad("max_speed_mps must be positive");
  if (!finite(coarse_forward_min_m) || !finite(coarse_forward_max_m) || coarse_forward_max_m < coarse_forward_min_m)
    return bad("coarse_forward_min_m / coarse_forward_max_m must be finite, min <= max");
  if (!(coarse_forward_step_m > 0.0) || !finite(coarse_forward_step_m) ||
      (coarse_forward_max_m - coarse_forward_min_m) / coarse_forward_step_m > 2000.0)
    return bad("coarse_forward_step_m must be positive, at most 2000 steps");
  if (!(coarse_yaw_max_rad >= 0.0) || !finite(coarse_yaw_max_rad) || coarse_yaw_max_rad > 1.0)
    return bad("coarse_yaw_max_rad must be in [0, 1]");
  if (!(coarse_yaw_step_rad > 0.0) || !finite(coarse_yaw_step_rad) || coarse_yaw_max_rad / coarse_yaw_step_rad > 200.0)
    return bad("coarse_yaw_step_rad must be positive, at most 200 steps each side");
  if (coarse_iterations < 1 || coarse_iterations > 50) return bad("coarse_iterations must be in [1, 50]");
  if (!(max_turn_rate_rps > 0.0) || !finite(max_turn_rate_rps))
    return bad("max_turn_rate_rps must be positive");
  if (!(min_mean_grey >= 0.0 && min_mean_grey < max_mean_grey && max_mean_grey <= 255.0))
    return bad("need 0 <= min_mean_grey < max_mean_grey <= 255");
  if (!(min_grey_std >= 0.0) || !finite(min_grey_std)) return bad("min_grey_std must be >= 0");
  return true;
}

namespace {

using Clock = std::chrono::steady_clock;

/// Camera pose in the level ground frame G (the vehicle frame without its roll/pitch):
/// T_G_S = Rx(roll) Ry(pitch) T_BS... written as fromRollPitchYaw(roll, pitch, 0) * T_BS.
SE3d attitudeMount(const SE3d& T_BS, double roll, double pitch) {
  return SE3d::fromRollPitchYaw(roll, pitch, 0.0) * T_BS;
}

struct ImageStats {
  double mean = 0.0;
  double stddev = 0.0;
};

/// Mean and standard deviation of the grey levels on a sparse grid (every 4th pixel).
ImageStats imageStats(const ImageViewU8& img) {
  // Every 4th pixel of every 4th row, summed in integers (exact).
  std::uint64_t s = 0, s2 = 0;
  std::size_t n = 0;
  for (int v = 0; v < img.height; v += 4) {
    const std::uint8_t* r = img.row(v);
    std::uint32_t rs = 0, rs2 = 0;  // a row: below 2^32 for rows up to 66000 px
    for (int u = 0; u < img.width; u += 4) {
      const std::uint32_t g = r[u];
      rs += g;
      rs2 += g * g;
    }
    s += rs;
    s2 += rs2;
    n += static_cast<std::size_t>((img.width + 3) / 4);
  }
  ImageStats st;
  if (n == 0) return st;
  const double dn = static_cast<double>(n);
  st.mean = static_cast<double>(s) / dn;
  st.stddev = std::sqrt(std::max(0.0, static_cast<double>(s2) / dn - st.mean * st.mean));
  return st;
}

/// Closed-form least-squares SE(2) with a = T b (2D Procrustes) over index set idx.
std::optional<SE2d> fitSE2(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                           const std::vector<int>& idx) {
  if (idx.size() < 2) return std::nullopt;
  Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
  for (int i : idx) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(idx.size());
  mb /= static_cast<double>(idx.size());
  double sc = 0.0, ss = 0.0;
  for (int i : idx) {
    const Eigen::Vector2d pa = a[i] - ma, pb = b[i] - mb;
    sc += pb.dot(pa);
    ss += pb.x() * pa.y() - pb.y() * pa.x();
  }
  if (sc == 0.0 && ss == 0.0) return std::nullopt;
  const double th = std::atan2(ss, sc);
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(th).toRotationMatrix();
  const Eigen::Vector2d t = ma - R * mb;
  return SE2d(t.x(), t.y(), th);
}

/// Step from two points: a_k = T b_k for k = i, j (section 4.4 of seed 000).
std::optional<SE2d> twoPointSE2(const Eigen::Vector2d& ai, const Eigen::Vector2d& aj,
                                const Eigen::Vector2d& bi, const Eigen::Vector2d& bj) {
  const Eigen::Vector2d da = aj - ai, db = bj - bi;
  if (da.norm() < 1e-6 || db.norm() < 1e-6) return std::nullopt;
  const double gamma = std::atan2(da.y(), da.x()) - std::atan2(db.y(), db.x());
  const double c = std::cos(gamma), s = std::sin(gamma);
  const double tx = ai.x() - (c * bi.x() - s * bi.y());
  const double ty = ai.y() - (s * bi.x() + c * bi.y());
  return SE2d(tx, ty, gamma);
}

}  // namespace

// ============================================================================================

struct MonoGroundOdometer::Impl {
  // ---- configuration ----
  Camera camera0;  ///< as given
  SE3d T_BS;
  MonoGroundOptions opt;

  // ---- per image size ----
  Camera cam;  ///< scaled to the current image size
  int width = 0, height = 0;
  double sx = 1.0, sy = 1.0;  ///< image size / 640 x 480
  cv::Mat ground_ok;          ///< CV_8U: pixel sees the ground within max_ground_range_m
  int roi_top = 0;            ///< first row with usable ground

  // ---- state ----
  bool initialised = false;
  std::size_t frame_index = 0;
  TimeNs last_t_ns = 0;
  double nominal_dt_s = 0.0;  ///< median-ish frame interval (s)
  SE2d pose_W_V;
  SE2d velocity_step;  ///< last measured step per nominal_dt (for prediction)
  double last_step_dt_s = 0.0;
  bool motion_known = false;  ///< the last frame was tracked (coarse_start scans otherwise)
  MotionSinceMark since_mark;

  // seed state
  struct SeedFeature {
    Eigen::Vector2i uv;       ///< integer pixel position in the previous image
    Eigen::Vector2i motion;   ///< last motion (px)
    std::vector<float> patch; ///< patch of the previous image
  };
  std::vector<SeedFeature> seed_features;
  cv::Mat seed_window;  ///< W(i, j)

  // keyframe state
  struct KfFeature {
    Eigen::Vector2d uv_kf;           ///< pixel in the keyframe
    Eigen::Vector2d g_kf;            ///< ground point in the keyframe's level frame (m)
    Eigen::Matrix2d dG_duv;          ///< ground per pixel at the keyframe
    mono::PatchTemplate tmpl;        ///< template for the tracker
    Eigen::Vector2d uv_last;         ///< last tracked position (current image)
    bool alive = true;
  };
  std::vector<KfFeature> kf;
  SE2d pose_W_kf;      ///< pose of the keyframe
  double kf_roll = 0.0, kf_pitch = 0.0;  ///< keyframe attitude (rad)
  SE2d T_kf_last;      ///< last estimate of the current vehicle in the keyframe frame
  double roll = 0.0, pitch = 0.0;        ///< last attitude estimate
  std::size_t kf_initial = 0;    ///< features detected on the keyframe
  std::size_t kf_reference = 0;  ///< inliers on the first frame tracked against it
  bool bev_mode = false;         ///< this keyframe is tracked by bird's-eye registration
  int bev_unchecked = 0;         ///< bird's-eye keyframes made since corners were last looked for
  bool dense_grid = false;       ///< keyframes use the dense grid (much of the view off-ground)
  mono::BevRegistration bev;     ///< bird's-eye view of the ground (texture-poor ground)
  cv::Mat eig;  ///< scratch for corner responses

  Impl(const Camera& c, const SE3d& t, const MonoGroundOptions& o) : camera0(c), T_BS(t), opt(o) {}

  // ---------------------------------------------------------------------------------------
  void setSize(int w, int h) {
    if (w == width && h == height) return;
    if (w == camera0.width && h == camera0.height) {
      cam = camera0;
    } else {
      const double ar_img = static_cast<double>(w) / h;
      const double ar_cam = static_cast<double>(camera0.width) / camera0.height;
      if (std::abs(ar_img / ar_cam - 1.0) > 0.01)
        throw InvalidArgument("mono odometer: image of " + std::to_string(w) + "x" +
                              std::to_string(h) + " does not match the camera's " +
                              std::to_string(camera0.width) + "x" + std::to_string(camera0.height));
      cam = camera0.scaled(w, h);
    }
    width = w;
    height = h;
    sx = w / 640.0;
    sy = h / 480.0;
    // Usable ground: pixels whose ray meets the ground within max_ground_range_m.
    ground_ok = cv::Mat(h, w, CV_8U, cv::Scalar(0));
    roi_top = h;
    const int step = 4;
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; u += step) {
        const auto g = pixelToGround(cam, T_BS, Eigen::Vector2d(u, v));
        const bool ok = g && g->head<2>().norm() <= opt.max_ground_range_m;
        for (int k = u; k < std::min(w, u + step); ++k) ground_ok.at<std::uint8_t>(v, k) = ok ? 255 : 0;
        if (ok) roi_top = std::min(roi_top, v);
      }
    }
    if (opt.bev_enabled) bev.configure(cam, T_BS, opt.bev_length_m, opt.bev_width_m, opt.bev_resolution_m,
                                       opt.max_ground_range_m, opt.bev_highpass_m, opt.bev_keep_fraction,
                                       opt.bev_prefilter_sigma_px);
    initialised = false;
  }

  std::optional<Eigen::Vector2d> ground(const Eigen::Vector2d& uv, const SE3d& T_GS) const {
    const auto g = pixelToGround(cam, T_GS, uv);
    if (!g) return std::nullopt;
    return Eigen::Vector2d(g->x(), g->y());
  }

  // ---------------------------------------------------------------------------------------
  void resetState() {
    initialised = false;
    seed_features.clear();
    kf.clear();
    velocity_step = SE2d();
    last_step_dt_s = 0.0;
    motion_known = false;
    roll = pitch = 0.0;
    T_kf_last = SE2d();
    kf_reference = 0;
    bev_mode = false;
    bev_unchecked = 0;
    dense_grid = false;
    pose_W_V_pending_kf_ = false;
  }

  MonoGroundResult process(const ImageViewU8& img, TimeNs t_ns) {
    const auto t0 = Clock::now();
    if (!img.valid()) throw InvalidArgument("mono odometer: empty or invalid image view");
    setSize(img.width, img.height);
    MonoGroundResult r;
    r.frame_index = frame_index++;
    r.t_ns = t_ns;

    double dt_s = 0.0;
    if (has_time_) {
      if (t_ns <= last_t_ns)
        throw InvalidArgument("mono odometer: time stamps must increase (" + std::to_string(t_ns) +
                              " after " + std::to_string(last_t_ns) + ")");
      dt_s = static_cast<double>(t_ns - last_t_ns) * 1e-9;
      if (nominal_dt_s <= 0.0) {
        nominal_dt_s = dt_s;
      } else {
        const int k = static_cast<int>(std::lround(dt_s / nominal_dt_s));
        if (k >= 2 && std::abs(dt_s / nominal_dt_s - k) < 0.25) r.frames_skipped = k - 1;
        else if (k <= 1) nominal_dt_s = 0.9 * nominal_dt_s + 0.1 * dt_s;
      }
    }
    has_time_ = true;
    last_t_ns = t_ns;

    const ImageStats st = imageStats(img);
    std::string bad_image;
    if (st.mean < opt.min_mean_grey) bad_image = "black frame";
    else if (st.mean > opt.max_mean_grey) bad_image = "saturated frame";
    else if (st.stddev < opt.min_grey_std) bad_image = "no texture";

    if (!initialised) {
      if (!has_pose_) {
        // First frame (or first after reset): the world frame is the vehicle frame now.
        r.status = TrackingStatus::kInitializing;
        if (!bad_image.empty()) {
          r.message = bad_image + ": waiting for a usable frame";
        } else {
          pose_W_V = SE2d();
          since_mark.mark(pose_W_V);
          has_pose_ = true;
          startTracking(img);
          r.keyframe = true;
          initialised = true;
        }
      } else {
        // Recovering after a loss: the pose is carried by the prediction until a usable frame
        // gives a new reference.
        lose(r, dt_s, bad_image.empty() ? "re-initialised on this frame (pose kept)" : bad_image);
        if (bad_image.empty()) {
          startTracking(img);
          r.keyframe = true;
          initialised = true;
        }
      }
      finish(r, t0);
      return r;
    }

    if (!bad_image.empty()) {
      lose(r, dt_s, bad_image);
      initialised = false;  // restart on the next good frame, pose kept
      finish(r, t0);
      return r;
    }

    if (opt.method == MonoGroundMethod::kSeed) seedStep(img, r);
    else keyframeStep(img, dt_s, r);

    if (r.status == TrackingStatus::kTracking) {
      // Plausibility of the step.
      const double dts = std::max(dt_s, 1e-6);
      if (r.step.translation().norm() / dts > opt.max_speed_mps ||
          std::abs(r.step.theta()) / dts > opt.max_turn_rate_rps) {
        r.status = TrackingStatus::kLost;
        r.message = "implausible step (beyond the speed limits)";
      }
    }
    if (r.status == TrackingStatus::kTracking) {
      pose_W_V = pose_W_V * r.step;
      since_mark.add(r.step, pose_W_V);
      velocity_step = r.step;
      last_step_dt_s = dt_s;
      motion_known = true;
    } else {
      const std::string why = r.message;
      lose(r, dt_s, why);
      startTracking(img);  // recovery: new reference on this frame, pose kept
      r.keyframe = true;
    }
    finish(r, t0);
    return r;
  }

  bool has_pose_ = false;
  bool has_time_ = false;

  /// Lost frame: carry the pose forward by the prediction.
  void lose(MonoGroundResult& r, double dt_s, const std::string& why) {
    r.status = TrackingStatus::kLost;
    r.message = why;
    motion_known = false;
    SE2d pred;
    if (opt.predict_motion && last_step_dt_s > 0.0 && dt_s > 0.0)
      pred = SE2d::exp(velocity_step.log() * (dt_s / last_step_dt_s));
    r.step = pred;
    r.step_covariance = Eigen::Matrix3d::Identity() * 1e6;
    pose_W_V = pose_W_V * pred;
    since_mark.add(pred, pose_W_V);
    r.quality = 0.0;
  }

  void finish(MonoGroundResult& r, Clock::time_point t0) {
    r.pose_W_V = pose_W_V;
    r.pose3_W_V = pose_W_V.toSE3();
    r.time_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }

  void startTracking(const ImageViewU8& img) {
    if (opt.method == MonoGroundMethod::kSeed) {
      seed_features.clear();
      seedSearch(img);
    } else {
      makeKeyframe(img);
    }
  }

  // ======================================= seed ==========================================

  cv::Rect seedBox() const {
    const int bw = std::max(7, static_cast<int>(std::lround(opt.seed_box_width_px * sx)));
    const int bh = std::max(7, static_cast<int>(std::lround(opt.seed_box_height_px * sy)));
    const int cu = static_cast<int>(std::lround(opt.seed_box_col_px * sx));
    const int cv_ = static_cast<int>(std::lround(opt.seed_box_row_px * sy));
    cv::Rect box(cu - bw / 2, cv_ - bh / 2, bw, bh);
    return box & cv::Rect(0, 0, width, height);
  }

  int seedPatch() const { return opt.seed_patch_px; }

  const cv::Mat& window() {
    const int p = seedPatch();
    if (seed_window.rows != p) {
      seed_window = cv::Mat(p, p, CV_32F);
      const int n = p / 2;
      for (int j = -n; j <= n; ++j)
        for (int i = -n; i <= n; ++i)
          seed_window.at<float>(j + n, i + n) =
              opt.seed_window_sigma_px > 0.0
                  ? static_cast<float>(std::exp(-(i * i + j * j) /
                                                (2.0 * opt.seed_window_sigma_px * opt.seed_window_sigma_px)))
                  : 1.0f;
    }
    return seed_window;
  }

  std::vector<float> patchAt(const ImageViewU8& img, const Eigen::Vector2i& c) const {
    const int n = seedPatch() / 2;
    std::vector<float> p;
    p.reserve(static_cast<std::size_t>(seedPatch() * seedPatch()));
    for (int j = -n; j <= n; ++j) {
      const std::uint8_t* row = img.row(c.y() + j);
      for (int i = -n; i <= n; ++i) p.push_back(row[c.x() + i]);
    }
    return p;
  }

  /// Section 4.2: the strongest Shi-Tomasi corners in the box, away from tracked features.
  void seedSearch(const ImageViewU8& img) {
    const int want = opt.seed_features - static_cast<int>(seed_features.size());
    if (want <= 0) return;
    const cv::Rect box = seedBox();
    if (box.width < 7 || box.height < 7) return;
    const cv::Mat full(img.height, img.width, CV_8U, const_cast<std::uint8_t*>(img.data),
                       static_cast<std::size_t>(img.stride_bytes));
    std::vector<cv::Point2f> corners;
    cv::goodFeaturesToTrack(full(box), corners, opt.seed_features * 4, opt.seed_corner_quality,
                            opt.seed_min_distance_px, cv::noArray(), seedPatch());
    const int n = seedPatch() / 2;
    int added = 0;
    for (const auto& c : corners) {
      if (added >= want) break;
      const Eigen::Vector2i uv(static_cast<int>(std::lround(c.x)) + box.x,
                               static_cast<int>(std::lround(c.y)) + box.y);
      if (uv.x() < n || uv.y() < n || uv.x() >= width - n || uv.y() >= height - n) continue;
      bool near = false;
      for (const auto& f : seed_features)
        if ((f.uv - uv).cast<double>().norm() < opt.seed_min_distance_px) near = true;
      if (near) continue;
      if (!ground(uv.cast<double>(), T_BS)) continue;
      seed_features.push_back({uv, Eigen::Vector2i::Zero(), patchAt(img, uv)});
      ++added;
    }
  }

  /// Section 4.3: windowed SSD over the search box at the predicted position.
  std::optional<Eigen::Vector2i> seedMatch(const ImageViewU8& img, const SeedFeature& f) {
    const cv::Mat& W = window();
    const int p = seedPatch(), n = p / 2;
    const int s = opt.seed_search_px / 2;
    const Eigen::Vector2i c = f.uv + f.motion;  // search box centre
    if (c.x() - s < 0 || c.y() - s < 0 || c.x() + s >= width || c.y() + s >= height)
      return std::nullopt;  // the search box leaves the image
    const int r = s - n;    // shifts d in [-r, r]
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector2i best_uv = c;
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        double ssd = 0.0;
        int k = 0;
        for (int j = -n; j <= n; ++j) {
          const std::uint8_t* row = img.row(c.y() + dy + j) + c.x() + dx;
          const float* w = W.ptr<float>(j + n);
          for (int i = -n; i <= n; ++i, ++k) {
            const float d = f.patch[static_cast<std::size_t>(k)] - static_cast<float>(row[i]);
            ssd += static_cast<double>(w[i + n] * d * d);
          }
        }
        if (ssd < best) {
          best = ssd;
          best_uv = Eigen::Vector2i(c.x() + dx, c.y() + dy);
        }
      }
    }
    return best_uv;
  }

  void seedStep(const ImageViewU8& img, MonoGroundResult& r) {
    struct Tracked {
      std::size_t idx;
      Eigen::Vector2d g1, g2;
    };
    std::vector<Tracked> tr;
    std::vector<bool> keep(seed_features.size(), false);
    int rejected = 0;
    std::vector<Eigen::Vector2i> new_uv(seed_features.size());
    for (std::size_t i = 0; i < seed_features.size(); ++i) {
      const auto m = seedMatch(img, seed_features[i]);
      if (!m) {
        ++rejected;
        continue;
      }
      const auto g1 = ground(seed_features[i].uv.cast<double>(), T_BS);
      const auto g2 = ground(m->cast<double>(), T_BS);
      if (!g1 || !g2) {
        ++rejected;
        continue;
      }
      new_uv[i] = *m;
      tr.push_back({i, *g1, *g2});
    }
    // Validation: pairwise ground distances, frame to frame.
    const std::size_t n = tr.size();
    std::vector<bool> valid(n, true);
    for (std::size_t i = 0; i < n; ++i) {
      int significant = 0;
      for (std::size_t j = 0; j < n; ++j) {
        if (i == j) continue;
        const double d1 = (tr[i].g1 - tr[j].g1).norm(), d2 = (tr[i].g2 - tr[j].g2).norm();
        if (std::abs(d2 - d1) >= opt.seed_distance_change_m) ++significant;
      }
      if (n >= 2 && significant >= 0.5 * static_cast<double>(n)) valid[i] = false;
    }
    std::vector<Eigen::Vector2d> a, b;  // a = 1F (previous), b = 2F (current)
    for (std::size_t i = 0; i < n; ++i) {
      if (!valid[i]) {
        ++rejected;
        continue;
      }
      a.push_back(tr[i].g1);
      b.push_back(tr[i].g2);
      keep[tr[i].idx] = true;
    }
    // Section 4.4: candidates from every pair, least summed squared error wins.
    double best = std::numeric_limits<double>::infinity();
    std::optional<SE2d> best_T;
    for (std::size_t i = 0; i < a.size(); ++i) {
      for (std::size_t j = i + 1; j < a.size(); ++j) {
        const auto T = twoPointSE2(a[i], a[j], b[i], b[j]);
        if (!T) continue;
        double err = 0.0;
        for (std::size_t k = 0; k < a.size(); ++k) err += ((*T) * b[k] - a[k]).squaredNorm();
        if (err < best) {
          best = err;
          best_T = T;
        }
      }
    }
    // Update the features: positions, last motion, patches of this image; replace the others.
    std::vector<SeedFeature> next;
    for (std::size_t i = 0; i < seed_features.size(); ++i) {
      if (!keep[i]) continue;
      SeedFeature f = seed_features[i];
      f.motion = new_uv[i] - f.uv;
      f.uv = new_uv[i];
      const int h = seedPatch() / 2;
      if (f.uv.x() < h || f.uv.y() < h || f.uv.x() >= width - h || f.uv.y() >= height - h) continue;
      f.patch = patchAt(img, f.uv);
      next.push_back(std::move(f));
    }
    seed_features = std::move(next);
    seedSearch(img);
    r.features_used = static_cast<int>(a.size());
    r.features_rejected = rejected;
    r.features_tracked = static_cast<int>(n);
    if (!best_T) {
      r.status = TrackingStatus::kLost;
      r.message = "fewer than two valid features";
      return;
    }
    r.status = TrackingStatus::kTracking;
    r.step = *best_T;
    // Covariance: residual variance per coordinate, sum / (2n - 3); heading variance that over
    // the n features' squared spread about their centroid.
    const double dof = std::max<double>(1.0, 2.0 * static_cast<double>(a.size()) - 3.0);
    const double var = std::max(best / dof, 1e-8);
    Eigen::Vector2d mb = Eigen::Vector2d::Zero();
    for (const auto& p : b) mb += p;
    mb /= static_cast<double>(b.size());
    double spread = 0.0;
    for (const auto& p : b) spread += (p - mb).squaredNorm();
    r.step_covariance = Eigen::Matrix3d::Identity() * (var / static_cast<double>(a.size()));
    r.step_covariance(2, 2) = var / std::max(spread, 1e-6);
    r.quality = static_cast<double>(a.size()) / std::max(1.0, static_cast<double>(opt.seed_features));
    r.rms_px = 0.0;
  }

  // ===================================== keyframe ========================================

  void makeKeyframe(const ImageViewU8& img) {
    kf.clear();
    // On texture-poor ground, corners are looked for only every bev_corner_check_keyframes
    // bird's-eye keyframes (the detection costs more than the registration of ~10 frames).
    if (bev_mode && ++bev_unchecked < opt.bev_corner_check_keyframes && bev.setKeyframe(img)) {
      keyframeMade(0);
      return;
    }
    bev_unchecked = 0;
    const SE3d T_GS = attitudeMount(T_BS, roll, pitch);
    const int half = opt.patch_px / 2 + 1;
    const int border = std::max(half + 1, static_cast<int>(std::lround(opt.border_px * sx)));
    const int top = std::max(roi_top, border);
    const int bottom = height - border;
    const int left = border, right = width - border;
    if (bottom - top < 8 || right - left < 8) return;
    const cv::Mat full(img.height, img.width, CV_8U, const_cast<std::uint8_t*>(img.data),
                       static_cast<std::size_t>(img.stride_bytes));
    const cv::Rect roi(left, top, right - left, bottom - top);
    cv::cornerMinEigenVal(full(roi), eig, 5, 3);
    // OpenCV scales the tensor by 1 / (4 * 5 * 255)^2 ... bring it back to grey levels^2 per
    // pixel of Sobel gradient: multiply by (255 * 4)^2 ... see docs; we use grey levels.
    const double to_grey = 255.0 * 255.0;
    const int dense = dense_grid ? opt.dense_grid_factor : 1;
    const int gc = opt.grid_cols * dense, gr = opt.grid_rows * dense;
    for (int cy = 0; cy < gr; ++cy) {
      for (int cx = 0; cx < gc; ++cx) {
        const int u0 = roi.width * cx / gc, u1 = roi.width * (cx + 1) / gc;
        const int v0 = roi.height * cy / gr, v1 = roi.height * (cy + 1) / gr;
        float best = 0.0f;
        int bu = -1, bv = -1;
        for (int v = v0; v < v1; ++v) {
          const float* e = eig.ptr<float>(v);
          const std::uint8_t* ok = ground_ok.ptr<std::uint8_t>(v + top);
          for (int u = u0; u < u1; ++u) {
            if (e[u] > best && ok[u + left]) {
              best = e[u];
              bu = u;
              bv = v;
            }
          }
        }
        if (bu < 0 || static_cast<double>(best) * to_grey < opt.min_corner_response) continue;
        KfFeature f;
        f.uv_kf = Eigen::Vector2d(bu + left, bv + top);
        const auto g = ground(f.uv_kf, T_GS);
        if (!g) continue;
        f.g_kf = *g;
        // Ground per pixel: inverse of d(uv)/d(ground).
        Eigen::Matrix2d duv_dg;
        if (!pixelPerGround(f.g_kf, T_GS.inverse(), &duv_dg, nullptr)) continue;
        if (std::abs(duv_dg.determinant()) < 1e-12) continue;
        f.dG_duv = duv_dg.inverse();
        if (!mono::makeTemplate(img, bu + left, bv + top, opt.patch_px / 2, &f.tmpl)) continue;
        f.uv_last = f.uv_kf;
        kf.push_back(std::move(f));
      }
    }
    const std::size_t corners = kf.size();
    bev_mode = false;
    if (opt.bev_enabled && static_cast<int>(kf.size()) < opt.bev_below_features) {
      // Too few corners (sand, concrete): register the ground region directly instead.
      bev_mode = bev.setKeyframe(img);
      if (bev_mode) kf.clear();
    }
    keyframeMade(corners);
  }

  /// The new keyframe's bookkeeping (features: corners detected on it).
  void keyframeMade(std::size_t features) {
    kf_initial = features;
    kf_reference = 0;
    pose_W_kf = pose_W_V;
    kf_roll = roll;
    kf_pitch = pitch;
    T_kf_last = SE2d();
  }

  /// Pixel of level-frame ground point g seen from camera pose T_SG, and d(uv)/d(g).
  bool pixelPerGround(const Eigen::Vector2d& g, const SE3d& T_SG, Eigen::Matrix2d* duv_dg,
                      Eigen::Vector2d* uv) const {
    const Eigen::Vector3d p = T_SG * Eigen::Vector3d(g.x(), g.y(), 0.0);
    Eigen::Vector2d px;
    Eigen::Matrix<double, 2, 3> J;
    if (!cam.project(p, &px, duv_dg ? &J : nullptr)) return false;
    if (duv_dg) *duv_dg = J * T_SG.rotation().leftCols<2>();
    if (uv) *uv = px;
    return true;
  }

  /// Pose of the current camera relative to the keyframe's level frame.
  SE3d cameraInKf(const SE2d& T_kf_cur, double rl, double pt) const {
    return T_kf_cur.toSE3() * attitudeMount(T_BS, rl, pt);
  }

  void keyframeStep(const ImageViewU8& img, double dt_s, MonoGroundResult& r) {
    // Prediction of the current vehicle pose in the keyframe frame.
    SE2d pred_step;
    if (opt.predict_motion && last_step_dt_s > 0.0)
      pred_step = SE2d::exp(velocity_step.log() * (dt_s / last_step_dt_s));
    SE2d T_kf_pred = T_kf_last * pred_step;
    if (bev_mode) {
      bevStep(img, T_kf_pred, r);
      return;
    }
    if (opt.coarse_start && !motion_known) T_kf_pred = coarseStart(img);
    const SE3d T_S_kf = cameraInKf(T_kf_pred, roll, pitch).inverse();

    // Track every live feature through the predicted local warp.
    std::vector<int> idx;
    std::vector<Eigen::Vector2d> uv_meas;
    std::vector<Eigen::Matrix2d> warp_meas;  // A of each track
    std::vector<double> rms_meas;            // its RMS grey residual
    int rejected = 0;
    const int h = opt.patch_px / 2;
    for (std::size_t i = 0; i < kf.size(); ++i) {
      KfFeature& f = kf[i];
      if (!f.alive) continue;
      Eigen::Matrix2d duv_dg;
      Eigen::Vector2d uv_pred;
      if (!pixelPerGround(f.g_kf, T_S_kf, &duv_dg, &uv_pred)) {
        f.alive = false;
        ++rejected;
        continue;
      }
      const Eigen::Matrix2d A = duv_dg * f.dG_duv;  // keyframe pixel -> current pixel
      const double reach = h * (std::abs(A(0, 0)) + std::abs(A(0, 1)) + std::abs(A(1, 0)) +
                                std::abs(A(1, 1))) + 2.0;
      if (uv_pred.x() < reach || uv_pred.y() < reach || uv_pred.x() >= width - 1 - reach ||
          uv_pred.y() >= height - 1 - reach) {
        f.alive = false;
        ++rejected;
        continue;
      }
      Eigen::Vector2d c = uv_pred;
      const auto res = mono::trackPatch(img, f.tmpl, A, &c, opt.klt_iterations, opt.klt_epsilon_px);
      if (!res || *res > opt.klt_max_residual) {
        ++rejected;
        continue;
      }
      idx.push_back(static_cast<int>(i));
      uv_meas.push_back(c);
      warp_meas.push_back(A);
      rms_meas.push_back(*res);
    }
    r.features_tracked = static_cast<int>(idx.size());
    const int n = static_cast<int>(idx.size());
    if (n < opt.min_inliers) {
      r.status = TrackingStatus::kLost;
      r.message = "too few features tracked (" + std::to_string(n) + ")";
      r.features_rejected = rejected;
      return;
    }

    // RANSAC on the ground: a = keyframe ground point, b = current ground point.
    const SE3d T_GS_cur = attitudeMount(T_BS, roll, pitch);
    std::vector<Eigen::Vector2d> a, b;
    std::vector<double> m_per_px;
    std::vector<Eigen::Matrix2d> info_px, info_g;  // expected tracking error: inverse covariances
    std::vector<Eigen::Matrix2d> cov_g;            // ... and the ground error's covariance
    std::vector<int> ok;  // indices into idx
    const bool weighted = opt.noise_weighted_fit;
    double noise2 = 0.25;  // image noise s^2 (grey levels^2): median squared track residual
    if (weighted) {
      std::vector<double> r2(rms_meas.size());
      for (std::size_t k = 0; k < r2.size(); ++k) r2[k] = rms_meas[k] * rms_meas[k];
      std::nth_element(r2.begin(), r2.begin() + static_cast<std::ptrdiff_t>(r2.size() / 2), r2.end());
      noise2 = std::max(noise2, r2[r2.size() / 2]);
    }
    const double floor2 = opt.tracking_noise_floor_px * opt.tracking_noise_floor_px;
    for (int k = 0; k < n; ++k) {
      const auto g = ground(uv_meas[static_cast<std::size_t>(k)], T_GS_cur);
      if (!g) continue;
      const KfFeature& f = kf[static_cast<std::size_t>(idx[static_cast<std::size_t>(k)])];
      a.push_back(f.g_kf);
      b.push_back(*g);
      m_per_px.push_back(std::max(f.dG_duv.col(0).norm(), f.dG_duv.col(1).norm()));
      if (weighted) {
        // Covariance of the tracked position in the current image, and of the ground error in
        // the keyframe's ground frame (through keyframe pixels: A^-1, then dG/duv).
        const Eigen::Matrix2d& A = warp_meas[static_cast<std::size_t>(k)];
        const Eigen::Matrix2d Sc = noise2 * A * f.tmpl.H_inv * A.transpose() + floor2 * Eigen::Matrix2d::Identity();
        const Eigen::Matrix2d Ai = A.inverse();
        const Eigen::Matrix2d G = f.dG_duv * Ai;
        const Eigen::Matrix2d Sg = G * Sc * G.transpose();
        info_px.push_back(Sc.inverse());
        info_g.push_back(Sg.inverse());
        cov_g.push_back(Sg);
      }
      ok.push_back(k);
    }
    const int m = static_cast<int>(a.size());
    if (m < opt.min_inliers) {
      r.status = TrackingStatus::kLost;
      r.message = "too few tracks on the ground (" + std::to_string(m) + ")";
      r.features_rejected = rejected + (n - m);
      return;
    }
    std::vector<Eigen::Vector2d> zm(static_cast<std::size_t>(m));
    for (int k = 0; k < m; ++k)
      zm[static_cast<std::size_t>(k)] = uv_meas[static_cast<std::size_t>(ok[static_cast<std::size_t>(k)])];

    // Robust Gauss-Newton on pixels: x, y, theta of T_kf_cur and roll, pitch of the camera,
    // from an inlier set; the first pass keeps that set, the later ones re-classify: weighted,
    // with the RANSAC threshold halved pass by pass down to the final one (Mahalanobis
    // distances, inliers within thr, Huber beyond thr / 2); otherwise with the final pixel
    // threshold (inliers within 2 thr, Huber beyond thr).
    const int np = opt.estimate_attitude ? 5 : 3;
    const double prior_w = 1.0 / (opt.attitude_prior_rad * opt.attitude_prior_rad);
    struct Fit {
      Eigen::Matrix<double, 5, 1> xi;
      std::vector<char> is_in;
      Eigen::Matrix<double, 5, 5> H = Eigen::Matrix<double, 5, 5>::Identity();
      double rms = 0.0;
      int n_in = 0;
    };
    double ransac_sigma = opt.ransac_threshold_sigma;  // doubled when RANSAC finds too few
    const auto refine = [&](Fit& F, int iterations, bool first_pass) {
      for (int it = 0; it < iterations; ++it) {
        const auto poseOf = [&](const Eigen::Matrix<double, 5, 1>& x) {
          return cameraInKf(SE2d(x(0), x(1), x(2)), x(3), x(4)).inverse();
        };
        const SE3d T0s = poseOf(F.xi);
        SE3d Td[5];
        const double eps[5] = {1e-5, 1e-5, 1e-6, 1e-6, 1e-6};
        for (int p = 0; p < np; ++p) {
          Eigen::Matrix<double, 5, 1> x = F.xi;
          x(p) += eps[p];
          Td[p] = poseOf(x);
        }
        Eigen::Matrix<double, 5, 5> H = Eigen::Matrix<double, 5, 5>::Zero();
        Eigen::Matrix<double, 5, 1> g = Eigen::Matrix<double, 5, 1>::Zero();
        double sse = 0.0;
        int n_in = 0;
        const bool keep_set = first_pass && it == 0;
        // Weighted: from the RANSAC threshold down to the final one, halving each pass.
        const double thr =
            weighted ? (first_pass ? std::max(opt.inlier_threshold_sigma, std::ldexp(ransac_sigma, -it))
                                   : opt.inlier_threshold_sigma)
                     : (keep_set ? opt.ransac_threshold_px : opt.inlier_threshold_px);
        const double cut = weighted ? thr : 2.0 * thr;
        const double hub = weighted ? 0.5 * thr : thr;
        for (int k = 0; k < m; ++k) {
          const std::size_t kk = static_cast<std::size_t>(k);
          const Eigen::Vector3d P(a[kk].x(), a[kk].y(), 0.0);
          const Eigen::Vector3d pc = T0s * P;
          Eigen::Vector2d uv;
          Eigen::Matrix<double, 2, 3> Jp;
          if (!cam.project(pc, &uv, &Jp)) {
            F.is_in[kk] = 0;
            continue;
          }
          const Eigen::Vector2d e = uv - zm[kk];
          const double en = e.norm();
          const Eigen::Matrix2d Wk = weighted ? info_px[kk] : Eigen::Matrix2d::Identity();
          const double dn = weighted ? std::sqrt(e.dot(Wk * e)) : en;
          if (!keep_set) F.is_in[kk] = dn < cut ? 1 : 0;
          if (!F.is_in[kk]) continue;
          Eigen::Matrix<double, 2, 5> J = Eigen::Matrix<double, 2, 5>::Zero();
          for (int p = 0; p < np; ++p) J.col(p) = Jp * ((Td[p] * P - pc) / eps[p]);
          const double w = dn <= hub ? 1.0 : hub / dn;  // Huber
          H += w * J.transpose() * Wk * J;
          g += w * J.transpose() * Wk * e;
          sse += en * en;
          ++n_in;
        }
        F.n_in = n_in;
        if (n_in < opt.min_inliers) break;
        F.rms = std::sqrt(sse / n_in);
        if (np == 5) {
          H(3, 3) += prior_w;
          H(4, 4) += prior_w;
          g(3) += prior_w * F.xi(3);
          g(4) += prior_w * F.xi(4);
        } else {
          for (int p = 3; p < 5; ++p) H(p, p) = 1.0;
        }
        F.H = H;
        const Eigen::Matrix<double, 5, 1> dx = H.ldlt().solve(-g);
        if (!dx.allFinite()) break;
        F.xi += dx;
        // Converged (1 um, 0.1 urad) once the threshold is the final one.
        if (dx.head<2>().norm() < 1e-6 && std::abs(dx(2)) < 1e-7 && (!weighted || cut <= opt.inlier_threshold_sigma))
          break;
      }
    };
    const auto startFit = [&](const std::vector<int>& set, const std::optional<SE2d>& T) {
      Fit F;
      auto T0 = fitSE2(a, b, set);
      if (!T0) T0 = T ? *T : T_kf_pred;
      F.xi << T0->x(), T0->y(), T0->theta(), roll, pitch;
      F.is_in.assign(static_cast<std::size_t>(m), 0);
      for (int k : set) F.is_in[static_cast<std::size_t>(k)] = 1;
      return F;
    };

    // RANSAC on the ground: a = keyframe ground point, b = current ground point. Weighted
    // (noise_weighted_fit): locally optimised RANSAC - every new best consensus of the two-point
    // SE(2) model is refined with the full model (attitude included, which the two-point model
    // lacks: vibration) and scored by its inliers under the final threshold minus the points
    // below its plane; the best refined fit wins. Otherwise the largest consensus is refined
    // once.
    //
    // The ground is the lowest surface in view: a point above it (bench, plant) seen through
    // the flat-ground model appears to move against the camera's displacement dc, by
    // (s - 1) dc with s = h / (h - z) > 1; a point below a hypothesis' plane moves with dc.
    // A consensus set on an elevated plane (e.g. a band of a bench face) therefore leaves the
    // true ground points below it. Points significantly below (beyond below_plane_margin_m and
    // inlier_threshold_sigma standard deviations) count against a hypothesis.
    const Eigen::Vector2d cam_g = T_BS.translation().head<2>();
    const double eta_min = opt.below_plane_margin_m / std::max(1e-3, T_BS.translation().z());
    const bool check_below = weighted && opt.prefer_lowest_plane;
    const auto countBelow = [&](const SE2d& T, const std::vector<char>* skip) {
      if (!check_below) return 0;
      const Eigen::Matrix2d R = T.rotation();
      const Eigen::Vector2d t = T.translation();
      const Eigen::Vector2d dc = R * cam_g + t - cam_g;
      const double dc2 = dc.squaredNorm();
      if (!(dc2 > 0.0)) return 0;
      const double k2 = opt.inlier_threshold_sigma * opt.inlier_threshold_sigma;
      int below = 0;
      for (int k = 0; k < m; ++k) {
        const std::size_t kk = static_cast<std::size_t>(k);
        if (skip && (*skip)[kk]) continue;
        const double d = (R * b[kk] + t - a[kk]).dot(dc);  // (1 - s) |dc|^2
        if (d > eta_min * dc2 && d * d > k2 * dc.dot(cov_g[kk] * dc)) ++below;
      }
      return below;
    };

    // Weighted: when no hypothesis reaches min_inliers (a model error beyond the RANSAC
    // threshold, e.g. strong vibration), RANSAC runs again with the threshold doubled, twice
    // at most.
    std::vector<int> inl;
    std::optional<Fit> best;
    for (int attempt = 0; attempt < (weighted ? 3 : 1); ++attempt) {
      if (attempt > 0) {
        if (best && best->n_in >= opt.min_inliers) break;
        ransac_sigma *= 2.0;
        inl.clear();
        best.reset();
      }
      int best_score = std::numeric_limits<int>::min();
      int best_loose = std::numeric_limits<int>::min();
      int lo_iterations = 2;  // enough passes to reach the final threshold, and one more
      while (std::ldexp(ransac_sigma, -(lo_iterations - 1)) > opt.inlier_threshold_sigma) ++lo_iterations;
      std::minstd_rand rng(12345u + static_cast<unsigned>(frame_index));
      std::uniform_int_distribution<int> pick(0, m - 1);
      std::vector<int> cur;
      const double thr2 = ransac_sigma * ransac_sigma;
      // The prediction itself is the first hypothesis.
      // Adaptive termination (Fischler and Bolles): stop once a better consensus is unlikely,
      // after N = log(1 - p) / log(1 - w^2) draws for the best consensus fraction w so far
      // (p = 0.9999; at least 16 draws, at most ransac_iterations).
      int needed = opt.ransac_iterations;
      for (int it = 0; it <= std::min(needed, opt.ransac_iterations); ++it) {
        std::optional<SE2d> T;
        if (it == 0) {
          T = T_kf_pred;
        } else {
          const int i = pick(rng), j = pick(rng);
          if (i == j) continue;
          T = twoPointSE2(a[static_cast<std::size_t>(i)], a[static_cast<std::size_t>(j)],
                          b[static_cast<std::size_t>(i)], b[static_cast<std::size_t>(j)]);
        }
        if (!T) continue;
        cur.clear();
        const Eigen::Matrix2d RT = T->rotation();
        const Eigen::Vector2d tT = T->translation();
        for (int k = 0; k < m; ++k) {
          const std::size_t kk = static_cast<std::size_t>(k);
          const Eigen::Vector2d eg = RT * b[kk] + tT - a[kk];
          if (weighted ? eg.dot(info_g[kk] * eg) < thr2
                       : eg.norm() < opt.ransac_threshold_px * m_per_px[kk])
            cur.push_back(k);
        }
        if (cur.size() > inl.size()) {
          const double w = static_cast<double>(cur.size()) / m;
          if (w >= 1.0) needed = 16;
          else needed = std::max(16, static_cast<int>(std::ceil(std::log(1e-4) / std::log(1.0 - w * w))));
        }
        if (!weighted) {
          if (cur.size() > inl.size()) inl = cur;
          continue;
        }
        const int loose = static_cast<int>(cur.size()) - countBelow(*T, nullptr);
        if (loose <= best_loose) continue;
        best_loose = loose;
        if (cur.size() > inl.size()) inl = cur;
        if (static_cast<int>(cur.size()) >= opt.min_inliers) {
          Fit F = startFit(cur, T);
          refine(F, lo_iterations, true);
          const int score = F.n_in - countBelow(SE2d(F.xi(0), F.xi(1), F.xi(2)), &F.is_in);
          if (!best || score > best_score) {
            best = std::move(F);
            best_score = score;
          }
        }
      }
    }
    if (static_cast<int>(inl.size()) < opt.min_inliers) {
      r.status = TrackingStatus::kLost;
      r.message = "too few RANSAC inliers (" + std::to_string(inl.size()) + " of " + std::to_string(m) + ")";
      r.features_rejected = rejected + (n - static_cast<int>(inl.size()));
      return;
    }
    Fit fit = best ? *best : startFit(inl, std::nullopt);
    refine(fit, opt.fit_iterations, !best);
    const Eigen::Matrix<double, 5, 1>& xi = fit.xi;
    const Eigen::Matrix<double, 5, 5>& H_last = fit.H;
    const double rms = fit.rms;
    const int n_in = fit.n_in;
    if (n_in < opt.min_inliers) {
      r.status = TrackingStatus::kLost;
      r.message = "too few inliers in the final fit (" + std::to_string(n_in) + ")";
      r.features_rejected = rejected + n - n_in;
      return;
    }
    const SE2d T_kf_cur(xi(0), xi(1), xi(2));
    r.status = TrackingStatus::kTracking;
    r.step = T_kf_last.inverse() * T_kf_cur;
    T_kf_last = T_kf_cur;
    if (opt.estimate_attitude) {
      roll = xi(3);
      pitch = xi(4);
    }
    r.roll = roll;
    r.pitch = pitch;
    r.rms_px = rms;
    r.features_used = n_in;
    r.features_rejected = rejected + (n - n_in);
    // Weighted: H is already the information (noise model); otherwise scale by the RMS.
    const double sigma2 = weighted ? 1.0 : std::max(rms * rms, 0.01);  // at least (0.1 px)^2
    const Eigen::Matrix<double, 5, 5> C = H_last.inverse() * sigma2;
    r.step_covariance = C.topLeftCorner<3, 3>();
    bool redetect = false;
    if (kf_reference == 0) {
      kf_reference = static_cast<std::size_t>(n_in);
      // Once much of the view is seen to be off the ground, stay dense until reset().
      const double fraction =
          static_cast<double>(n_in) / static_cast<double>(std::max<std::size_t>(1, kf_initial));
      if (!dense_grid && opt.dense_grid_factor > 1 && fraction < opt.dense_below_inlier_fraction) {
        dense_grid = true;
        redetect = true;  // take a dense keyframe now
      }
    }
    const double ratio = static_cast<double>(n_in) / static_cast<double>(std::max<std::size_t>(1, kf_reference));
    r.quality = std::clamp(ratio, 0.0, 1.0) / (1.0 + (rms / 0.3) * (rms / 0.3));

    // Keep the tracked positions; decide on a new keyframe.
    for (int k = 0; k < m; ++k) {
      KfFeature& f = kf[static_cast<std::size_t>(idx[static_cast<std::size_t>(ok[static_cast<std::size_t>(k)])])];
      f.uv_last = zm[static_cast<std::size_t>(k)];
    }
    if (redetect || n_in < opt.keyframe_min_inliers ||
        static_cast<double>(n_in) < opt.keyframe_min_fraction * static_cast<double>(kf_reference)) {
      pose_W_V_pending_kf_ = true;
    }
  }

  bool pose_W_V_pending_kf_ = false;

  /// coarse_start: the best planar motion (keyframe frame) of a grid of forward distances x
  /// heading changes, scored by the keyframe patches tracked from where each one predicts them.
  SE2d coarseStart(const ImageViewU8& img) {
    const int h = opt.patch_px / 2;
    const double cap2 = opt.klt_max_residual * opt.klt_max_residual;
    const int nx = static_cast<int>(std::floor((opt.coarse_forward_max_m - opt.coarse_forward_min_m) /
                                               opt.coarse_forward_step_m + 1e-9)) + 1;
    const int ny = static_cast<int>(std::floor(opt.coarse_yaw_max_rad / opt.coarse_yaw_step_rad + 1e-9));
    SE2d best = T_kf_last;
    double best_cost = std::numeric_limits<double>::infinity();
    for (int ix = 0; ix < nx; ++ix) {
      const double x = opt.coarse_forward_min_m + ix * opt.coarse_forward_step_m;
      for (int iy = -ny; iy <= ny; ++iy) {
        const double th = iy * opt.coarse_yaw_step_rad;
        // A forward drive with a constant turn rate: the arc of length x turning by th.
        const SE2d step = SE2d::exp(Eigen::Vector3d(x, 0.0, th));
        const SE2d T = T_kf_last * step;
        const SE3d T_S_kf = cameraInKf(T, roll, pitch).inverse();
        double cost = 0.0;
        int used = 0;
        for (const KfFeature& f : kf) {
          if (!f.alive) continue;
          Eigen::Matrix2d duv_dg;
          Eigen::Vector2d c;
          if (!pixelPerGround(f.g_kf, T_S_kf, &duv_dg, &c)) {
            cost += cap2;
            continue;
          }
          const Eigen::Matrix2d A = duv_dg * f.dG_duv;
          const double reach = h * (std::abs(A(0, 0)) + std::abs(A(0, 1)) + std::abs(A(1, 0)) +
                                    std::abs(A(1, 1))) + 2.0;
          if (c.x() < reach || c.y() < reach || c.x() >= width - 1 - reach || c.y() >= height - 1 - reach) {
            cost += cap2;  // leaves the view: counts as lost
            continue;
          }
          const auto res = mono::trackPatch(img, f.tmpl, A, &c, opt.coarse_iterations, opt.klt_epsilon_px);
          cost += res ? std::min(*res * *res, cap2) : cap2;
          ++used;
        }
        if (used > 0 && cost < best_cost) {
          best_cost = cost;
          best = T;
        }
      }
    }
    return best;
  }

  void bevStep(const ImageViewU8& img, const SE2d& T_kf_pred, MonoGroundResult& r) {
    const mono::BevResult b = bev.align(img, T_kf_pred, opt.bev_iterations);
    r.features_tracked = b.pixels_valid;
    if (!b.ok) {
      r.status = TrackingStatus::kLost;
      r.message = "bird's-eye registration failed: " + b.message;
      return;
    }
    r.status = TrackingStatus::kTracking;
    r.step = T_kf_last.inverse() * b.T_kf_cur;
    T_kf_last = b.T_kf_cur;
    r.roll = roll;
    r.pitch = pitch;
    r.rms_px = b.rms;
    r.features_used = b.pixels_used;
    r.features_rejected = b.pixels_valid - b.pixels_used;
    r.step_covariance = b.covariance;
    r.quality = b.quality;
    if (b.T_kf_cur.translation().norm() > opt.bev_keyframe_distance_m ||
        std::abs(b.T_kf_cur.theta()) > opt.bev_keyframe_angle_rad || b.overlap < 0.6)
      pose_W_V_pending_kf_ = true;
  }
};

// ============================================================================================

MonoGroundOdometer::MonoGroundOdometer(const Camera& camera, const SE3d& T_BS,
                                       const MonoGroundOptions& options) {
  std::string why;
  if (!camera.isValid(&why)) throw InvalidArgument("mono odometer: invalid camera: " + why);
  if (!options.isValid(&why)) throw InvalidArgument("mono odometer: invalid options: " + why);
  if (!T_BS.translation().allFinite() || !T_BS.quaternion().coeffs().allFinite())
    throw InvalidArgument("mono odometer: T_BS is not finite");
  if (!(T_BS.translation().z() > 0.0))
    throw InvalidArgument("mono odometer: the camera must be above the ground (T_BS z > 0)");
  // The lower part of the image must see the ground.
  const auto g = pixelToGround(camera, T_BS, Eigen::Vector2d(0.5 * (camera.width - 1), camera.height - 1.0));
  if (!g) throw InvalidArgument("mono odometer: T_BS does not see the ground (bottom row misses it)");
  impl_ = std::make_unique<Impl>(camera, T_BS, options);
}

MonoGroundOdometer::~MonoGroundOdometer() = default;
MonoGroundOdometer::MonoGroundOdometer(MonoGroundOdometer&&) noexcept = default;
MonoGroundOdometer& MonoGroundOdometer::operator=(MonoGroundOdometer&&) noexcept = default;

MonoGroundResult MonoGroundOdometer::process(const ImageViewU8& image, TimeNs t_ns) {
  MonoGroundResult r = impl_->process(image, t_ns);
  if (impl_->pose_W_V_pending_kf_) {
    impl_->pose_W_V_pending_kf_ = false;
    if (r.status == TrackingStatus::kTracking) {
      const auto t0 = Clock::now();
      impl_->makeKeyframe(image);
      r.keyframe = true;
      r.time_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    }
  }
  return r;
}

void MonoGroundOdometer::reset() {
  impl_->resetState();
  impl_->has_pose_ = false;
  impl_->has_time_ = false;
  impl_->nominal_dt_s = 0.0;
}

void MonoGroundOdometer::mark() { impl_->since_mark.mark(impl_->pose_W_V); }

const MotionSinceMark& MonoGroundOdometer::sinceMark() const { return impl_->since_mark; }

const MonoGroundOptions& MonoGroundOdometer::options() const { return impl_->opt; }

}  // namespace agrivo
