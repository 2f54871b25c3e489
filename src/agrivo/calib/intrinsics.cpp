// Intrinsic calibration with OpenCV's calibrateCamera / cv::fisheye::calibrate.

#include "agrivo/calib/intrinsics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>

#include "agrivo/calib/cv_convert.h"
#include "agrivo/core/error.h"

namespace agrivo::calib {

CalibrationView makeView(const std::string& label, const BoardDetection& detection) {
  return CalibrationView{label, detection.image_points, detection.object_points};
}

bool IntrinsicsOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (fix_aspect_ratio && !(aspect_ratio > 0.0)) return fail("aspect_ratio must be positive");
  if (fix_aspect_ratio && model == DistortionModel::kEquidistant)
    return fail("the fisheye model cannot fix the aspect ratio");
  if (max_view_rms_px < 0.0 || reject_median_factor < 0.0 || max_rejection_rounds < 0)
    return fail("rejection limits must not be negative");
  if (min_views < 1 || recommended_views < min_views)
    return fail("min_views must be >= 1 and recommended_views >= min_views");
  if (!(max_rms_px > 0.0) || min_coverage < 0.0 || min_coverage > 1.0 || !(max_focal_std_rel > 0.0))
    return fail("trust limits out of range");
  if (coverage_cols < 1 || coverage_rows < 1) return fail("coverage grid must have cells");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  return true;
}

CoverageReport computeCoverage(const std::vector<CalibrationView>& views, int width, int height,
                               int grid_cols, int grid_rows, double cx, double cy) {
  CoverageReport c;
  c.cols = grid_cols;
  c.rows = grid_rows;
  c.counts.assign(static_cast<std::size_t>(grid_cols * grid_rows), 0);
  const double half_diag = 0.5 * std::hypot(width, height);
  double r_max = 0.0;
  for (const CalibrationView& v : views)
    for (const Eigen::Vector2d& p : v.image_points) {
      const int i = std::clamp(static_cast<int>((p.x() + 0.5) / width * grid_cols), 0, grid_cols - 1);
      const int j = std::clamp(static_cast<int>((p.y() + 0.5) / height * grid_rows), 0, grid_rows - 1);
      ++c.counts[static_cast<std::size_t>(j * grid_cols + i)];
      r_max = std::max(r_max, std::hypot(p.x() - cx, p.y() - cy));
    }
  const auto filled = std::count_if(c.counts.begin(), c.counts.end(), [](int n) { return n > 0; });
  c.fraction = static_cast<double>(filled) / static_cast<double>(c.counts.size());
  c.radial_extent = half_diag > 0.0 ? r_max / half_diag : 0.0;
  return c;
}

std::vector<double> reprojectionErrors(const Camera& camera, const SE3d& T_S_board,
                                       const CalibrationView& view) {
  std::vector<double> e;
  e.reserve(view.image_points.size());
  for (std::size_t k = 0; k < view.image_points.size(); ++k) {
    Eigen::Vector2d uv;
    if (!camera.project(T_S_board * view.object_points[k], &uv))
      e.push_back(std::numeric_limits<double>::infinity());
    else
      e.push_back((uv - view.image_points[k]).norm());
  }
  return e;
}

std::optional<SE3d> solveBoardPose(const Camera& camera, const CalibrationView& view) {
  if (view.image_points.size() < 4) return std::nullopt;
  // Normalised image coordinates through agrivo's own camera model: works for every model.
  std::vector<cv::Point2f> xy;
  std::vector<cv::Point3f> obj = toCv(view.object_points);
  for (const Eigen::Vector2d& uv : view.image_points) {
    Eigen::Vector3d ray;
    if (!camera.unproject(uv, &ray) || ray.z() <= 0.0) return std::nullopt;
    xy.emplace_back(static_cast<float>(ray.x() / ray.z()), static_cast<float>(ray.y() / ray.z()));
  }
  const cv::Mat I = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  try {
    bool planar = true;
    for (const auto& p : view.object_points) planar = planar && std::abs(p.z()) < 1e-12;
    if (!cv::solvePnP(obj, xy, I, cv::noArray(), rvec, tvec, false,
                      planar ? cv::SOLVEPNP_IPPE : cv::SOLVEPNP_EPNP))
      return std::nullopt;
    cv::solvePnPRefineLM(obj, xy, I, cv::noArray(), rvec, tvec);
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  return poseFromRvecTvec(rvec, tvec);
}

namespace {

struct Solve {
  bool ok = false;
  std::string failure;
  Camera camera;
  double rms = 0.0;
  std::vector<SE3d> T_S_board;  // per used view
  std::vector<double> stds;
};

Solve runOpenCv(const std::vector<const CalibrationView*>& views, int width, int height,
                const IntrinsicsOptions& o) {
  Solve s;
  const cv::Size size(width, height);
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, o.max_iterations,
                                  std::numeric_limits<double>::epsilon());
  try {
    if (o.model == DistortionModel::kEquidistant) {
      std::vector<std::vector<cv::Point3d>> obj;
      std::vector<std::vector<cv::Point2d>> img;
      for (const CalibrationView* v : views) {
        obj.emplace_back();
        img.emplace_back();
        for (const auto& p : v->object_points) obj.back().emplace_back(p.x(), p.y(), p.z());
        for (const auto& p : v->image_points) img.back().emplace_back(p.x(), p.y());
      }
      cv::Mat D = cv::Mat::zeros(4, 1, CV_64F);
      int flags = cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW;
      if (o.fix_principal_point) flags |= cv::fisheye::CALIB_FIX_PRINCIPAL_POINT;
      const cv::TermCriteria fc(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, std::max(100, o.max_iterations),
                                1e-12);
      s.rms = cv::fisheye::calibrate(obj, img, size, K, D, rvecs, tvecs, flags, fc);
      s.camera = cameraFromCv(width, height, K, D, DistortionModel::kEquidistant);
    } else {
      std::vector<std::vector<cv::Point3f>> obj;
      std::vector<std::vector<cv::Point2f>> img;
      for (const CalibrationView* v : views) {
        obj.push_back(toCv(v->object_points));
        img.push_back(toCv(v->image_points));
      }
      int flags = 0;
      if (o.fix_aspect_ratio) {
        flags |= cv::CALIB_FIX_ASPECT_RATIO;
        K.at<double>(0, 0) = o.aspect_ratio;
      }
      if (o.zero_tangent) flags |= cv::CALIB_ZERO_TANGENT_DIST;
      if (o.fix_k3) flags |= cv::CALIB_FIX_K3;
      if (o.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
      cv::Mat D = cv::Mat::zeros(5, 1, CV_64F);
      if (o.model == DistortionModel::kNone)
        flags |= cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3 | cv::CALIB_ZERO_TANGENT_DIST;
      cv::Mat std_intr, std_extr, per_view;
      s.rms = cv::calibrateCamera(obj, img, size, K, D, rvecs, tvecs, std_intr, std_extr, per_view, flags,
                                  criteria);
      s.camera = cameraFromCv(width, height, K, D, o.model);
      if (o.fix_k3 && o.model == DistortionModel::kRadTan) s.camera.distortion.resize(4);
      for (int k = 0; k < std::min(9, std_intr.rows); ++k) s.stds.push_back(std_intr.at<double>(k, 0));
    }
  } catch (const cv::Exception& e) {
    s.failure = std::string("OpenCV calibration failed: ") + e.msg;
    return s;
  }
  std::string why;
  if (!std::isfinite(s.rms) || !s.camera.isValid(&why)) {
    s.failure = "calibration diverged (" + (why.empty() ? std::string("non-finite error") : why) + ")";
    return s;
  }
  for (std::size_t k = 0; k < rvecs.size(); ++k) s.T_S_board.push_back(poseFromRvecTvec(rvecs[k], tvecs[k]));
  s.ok = true;
  return s;
}

double rmsOf(const std::vector<double>& e) {
  if (e.empty()) return 0.0;
  double s = 0.0;
  for (double v : e) s += v * v;
  return std::sqrt(s / static_cast<double>(e.size()));
}

}  // namespace

IntrinsicsResult calibrateIntrinsics(const std::vector<CalibrationView>& views, int width, int height,
                                     const IntrinsicsOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InvalidArgument("intrinsics options: " + why);
  if (width <= 0 || height <= 0) throw InvalidArgument("calibrateIntrinsics: image size must be positive");
  for (const CalibrationView& v : views)
    if (v.image_points.size() != v.object_points.size())
      throw InvalidArgument("view " + v.label + ": image and object point counts differ");

  IntrinsicsResult r;
  r.views.resize(views.size());
  std::vector<bool> use(views.size(), true);
  for (std::size_t k = 0; k < views.size(); ++k) {
    r.views[k].label = views[k].label;
    if (views[k].image_points.size() < 4) {
      use[k] = false;
      r.views[k].rejected_because = "fewer than 4 points";
    }
  }

  Solve s;
  for (int round = 0;; ++round) {
    std::vector<const CalibrationView*> used;
    for (std::size_t k = 0; k < views.size(); ++k)
      if (use[k]) used.push_back(&views[k]);
    if (static_cast<int>(used.size()) < options.min_views) {
      r.problems.push_back(fmt::format("only {} usable view(s); at least {} are needed", used.size(),
                                       options.min_views));
      return r;
    }
    s = runOpenCv(used, width, height, options);
    if (!s.ok) {
      r.problems.push_back(s.failure);
      return r;
    }
    // Per-view errors of the used views; reject outliers and repeat.
    std::vector<double> rms_used;
    std::size_t u = 0;
    for (std::size_t k = 0; k < views.size(); ++k) {
      if (!use[k]) continue;
      const std::vector<double> e = reprojectionErrors(s.camera, s.T_S_board[u], views[k]);
      r.views[k].rms_px = rmsOf(e);
      r.views[k].max_px = e.empty() ? 0.0 : *std::max_element(e.begin(), e.end());
      r.views[k].T_S_board = s.T_S_board[u];
      rms_used.push_back(r.views[k].rms_px);
      ++u;
    }
    if (options.max_view_rms_px <= 0.0 || round >= options.max_rejection_rounds) break;
    std::vector<double> sorted = rms_used;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double median = sorted[sorted.size() / 2];
    const double limit = std::max(options.max_view_rms_px, options.reject_median_factor * median);
    bool rejected = false;
    for (std::size_t k = 0; k < views.size(); ++k)
      if (use[k] && !(r.views[k].rms_px <= limit)) {
        use[k] = false;
        rejected = true;
        r.views[k].rejected_because =
            fmt::format("reprojection RMS {:.2f} px above the limit {:.2f} px", r.views[k].rms_px, limit);
      }
    if (!rejected) break;
  }

  r.ok = true;
  r.camera = s.camera;
  r.intrinsics_std = s.stds;
  std::vector<CalibrationView> used_views;
  std::vector<double> all_errors;
  for (std::size_t k = 0; k < views.size(); ++k) {
    ViewReport& vr = r.views[k];
    if (use[k]) {
      vr.used = true;
      used_views.push_back(views[k]);
      const std::vector<double> e = reprojectionErrors(r.camera, vr.T_S_board, views[k]);
      all_errors.insert(all_errors.end(), e.begin(), e.end());
    } else if (views[k].image_points.size() >= 4) {
      if (auto T = solveBoardPose(r.camera, views[k])) {
        vr.T_S_board = *T;
        const std::vector<double> e = reprojectionErrors(r.camera, *T, views[k]);
        vr.rms_px = rmsOf(e);
        vr.max_px = e.empty() ? 0.0 : *std::max_element(e.begin(), e.end());
      }
    }
  }
  r.views_used = static_cast<int>(used_views.size());
  r.rms_px = rmsOf(all_errors);
  r.coverage = computeCoverage(used_views, width, height, options.coverage_cols, options.coverage_rows,
                               r.camera.cx, r.camera.cy);

  if (r.views_used < options.recommended_views)
    r.problems.push_back(fmt::format("only {} view(s) used; {} or more are recommended", r.views_used,
                                     options.recommended_views));
  if (r.rms_px > options.max_rms_px)
    r.problems.push_back(fmt::format("reprojection RMS {:.3f} px is above {:.3f} px", r.rms_px, options.max_rms_px));
  if (r.coverage.fraction < options.min_coverage)
    r.problems.push_back(fmt::format(
        "poor coverage: points seen in {:.0f} % of the image's {}x{} cells (need {:.0f} %); move the "
        "board into the corners and edges",
        100.0 * r.coverage.fraction, r.coverage.cols, r.coverage.rows, 100.0 * options.min_coverage));
  // With a fixed aspect ratio OpenCV reports fx's std as 0 and fy's as the free focal length's.
  const double focal_std =
      r.intrinsics_std.size() >= 2 ? std::max(r.intrinsics_std[0], r.intrinsics_std[1]) : 0.0;
  if (focal_std > options.max_focal_std_rel * r.camera.fx)
    r.problems.push_back(fmt::format("focal length uncertain: std {:.2f} px ({:.2f} % of fx)", focal_std,
                                     100.0 * focal_std / r.camera.fx));
  r.trustworthy = r.problems.empty();
  return r;
}

}  // namespace agrivo::calib
