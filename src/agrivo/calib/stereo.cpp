// Stereo calibration with cv::stereoCalibrate and the checks of stereo.h.

#include "agrivo/calib/stereo.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>

#include "agrivo/calib/cv_convert.h"
#include "agrivo/core/error.h"

namespace agrivo::calib {

bool StereoOptions::Check(std::string* why) const {
  if (!intrinsics.Check(why)) return false;
  if (min_pairs < 1 || recommended_pairs < min_pairs || !(max_rms_px > 0.0) || !(max_row_error_px > 0.0) ||
      !(max_baseline_spread_rel > 0.0)) {
    if (why) *why = "stereo limits out of range";
    return false;
  }
  return true;
}

StereoRig StereoResult::rig(const SE3d& T_B_S0) const {
  StereoRig r;
  r.cam0 = cam0;
  r.cam1 = cam1;
  r.T_B_S0 = T_B_S0;
  r.T_B_S1 = T_B_S0 * T_S0_S1;
  return r;
}

namespace {

// The points of a pair seen in both views (matched by board coordinates).
struct Common {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img0, img1;
};

Common commonPoints(const StereoPair& p) {
  Common c;
  for (std::size_t i = 0; i < p.left.object_points.size(); ++i)
    for (std::size_t j = 0; j < p.right.object_points.size(); ++j)
      if (p.left.object_points[i] == p.right.object_points[j]) {
        const auto& o = p.left.object_points[i];
        c.obj.emplace_back(o.x(), o.y(), o.z());
        c.img0.emplace_back(p.left.image_points[i].x(), p.left.image_points[i].y());
        c.img1.emplace_back(p.right.image_points[j].x(), p.right.image_points[j].y());
        break;
      }
  return c;
}

struct Joint {
  bool ok = false;
  std::string failure;
  double rms = 0.0;
  Camera cam0, cam1;
  SE3d T_S1_S0;
};

template <typename P3, typename P2>
void split(const std::vector<Common>& cs, const std::vector<std::size_t>& idx, std::vector<std::vector<P3>>* obj,
           std::vector<std::vector<P2>>* i0, std::vector<std::vector<P2>>* i1) {
  for (std::size_t k : idx) {
    obj->emplace_back();
    i0->emplace_back();
    i1->emplace_back();
    for (std::size_t m = 0; m < cs[k].obj.size(); ++m) {
      const auto& o = cs[k].obj[m];
      obj->back().emplace_back(o.x, o.y, o.z);
      i0->back().emplace_back(cs[k].img0[m].x, cs[k].img0[m].y);
      i1->back().emplace_back(cs[k].img1[m].x, cs[k].img1[m].y);
    }
  }
}

Joint solveJoint(const std::vector<Common>& cs, const std::vector<std::size_t>& idx, const Camera& c0,
                 const Camera& c1, bool refine, int width, int height) {
  Joint j;
  cv::Mat K0 = cameraMatrix(c0), K1 = cameraMatrix(c1), D0 = distortionVector(c0), D1 = distortionVector(c1);
  cv::Mat R, T;
  const cv::Size size(width, height);
  try {
    if (c0.model == DistortionModel::kEquidistant) {
      std::vector<std::vector<cv::Point3d>> obj;
      std::vector<std::vector<cv::Point2d>> i0, i1;
      split(cs, idx, &obj, &i0, &i1);
      const int flags = refine ? cv::fisheye::CALIB_USE_INTRINSIC_GUESS | cv::fisheye::CALIB_FIX_SKEW
                               : cv::fisheye::CALIB_FIX_INTRINSIC;
      j.rms = cv::fisheye::stereoCalibrate(obj, i0, i1, K0, D0, K1, D1, size, R, T, flags,
                                           cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
    } else {
      std::vector<std::vector<cv::Point3f>> obj;
      std::vector<std::vector<cv::Point2f>> i0, i1;
      split(cs, idx, &obj, &i0, &i1);
      cv::Mat E, F;
      int flags = refine ? cv::CALIB_USE_INTRINSIC_GUESS : cv::CALIB_FIX_INTRINSIC;
      if (refine && c0.distortion.size() == 4) flags |= cv::CALIB_FIX_K3;
      j.rms = cv::stereoCalibrate(obj, i0, i1, K0, D0, K1, D1, size, R, T, E, F, flags,
                                  cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
    }
  } catch (const cv::Exception& e) {
    j.failure = std::string("OpenCV stereo calibration failed: ") + e.msg;
    return j;
  }
  j.cam0 = refine ? cameraFromCv(width, height, K0, D0, c0.model) : c0;
  j.cam1 = refine ? cameraFromCv(width, height, K1, D1, c1.model) : c1;
  if (refine && c0.model == DistortionModel::kRadTan) j.cam0.distortion.resize(c0.distortion.size());
  if (refine && c1.model == DistortionModel::kRadTan) j.cam1.distortion.resize(c1.distortion.size());
  cv::Mat rvec;
  cv::Rodrigues(R, rvec);
  j.T_S1_S0 = poseFromRvecTvec(rvec, T);
  j.ok = std::isfinite(j.rms);
  if (!j.ok) j.failure = "stereo calibration diverged";
  return j;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& t) {
  Eigen::Matrix3d S;
  S << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  return S;
}

// Ideal (undistorted) pixel of a distorted one, in the camera's own K.
bool undistortPixel(const Camera& cam, const Eigen::Vector2d& uv, Eigen::Vector3d* x) {
  Eigen::Vector3d ray;
  if (!cam.unproject(uv, &ray) || ray.z() <= 0.0) return false;
  *x = cam.K() * (ray / ray.z());
  return true;
}

}  // namespace

std::vector<double> rectifiedRowErrors(const StereoRig& rig, const std::vector<StereoPair>& pairs) {
  StereoRectifyOptions ro;
  ro.compute_maps = false;
  const StereoRectification rect = rectifyStereo(rig, ro);
  std::vector<double> out;
  auto rectify = [](const Camera& cam, const Eigen::Matrix3d& R, const Eigen::Matrix<double, 3, 4>& P,
                    const Eigen::Vector2d& uv, Eigen::Vector2d* r) {
    Eigen::Vector3d ray;
    if (!cam.unproject(uv, &ray)) return false;
    const Eigen::Vector3d p = R * ray;
    if (p.z() <= 0.0) return false;
    *r = Eigen::Vector2d(P(0, 0) * p.x() / p.z() + P(0, 2), P(1, 1) * p.y() / p.z() + P(1, 2));
    return true;
  };
  for (const StereoPair& pr : pairs) {
    const Common c = commonPoints(pr);
    for (std::size_t m = 0; m < c.obj.size(); ++m) {
      Eigen::Vector2d r0, r1;
      if (!rectify(rig.cam0, rect.R_R0_S0, rect.P0, {c.img0[m].x, c.img0[m].y}, &r0) ||
          !rectify(rig.cam1, rect.R_R1_S1, rect.P1, {c.img1[m].x, c.img1[m].y}, &r1))
        continue;
      out.push_back(rect.vertical ? std::abs(r0.x() - r1.x()) : std::abs(r0.y() - r1.y()));
    }
  }
  return out;
}

StereoResult calibrateStereo(const std::vector<StereoPair>& pairs, int width, int height,
                             const StereoOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InvalidArgument("stereo options: " + why);
  if (width <= 0 || height <= 0) throw InvalidArgument("calibrateStereo: image size must be positive");
  StereoResult r;
  std::vector<CalibrationView> lv, rv;
  for (const StereoPair& p : pairs) {
    if (!p.left.image_points.empty()) lv.push_back(p.left);
    if (!p.right.image_points.empty()) rv.push_back(p.right);
  }
  r.left = calibrateIntrinsics(lv, width, height, options.intrinsics);
  r.right = calibrateIntrinsics(rv, width, height, options.intrinsics);
  if (!r.left.ok || !r.right.ok) {
    for (const auto& pr : r.left.problems) r.problems.push_back("left camera: " + pr);
    for (const auto& pr : r.right.problems) r.problems.push_back("right camera: " + pr);
    return r;
  }
  // Pairs whose views both cameras used (a view rejected on one side drops the pair).
  auto usedLabel = [](const IntrinsicsResult& res, const std::string& label) {
    for (const ViewReport& v : res.views)
      if (v.label == label) return v.used;
    return false;
  };
  std::vector<Common> common;
  std::vector<StereoPair> used_pairs;
  for (const StereoPair& p : pairs) {
    if (p.left.image_points.empty() || p.right.image_points.empty()) continue;
    if (!usedLabel(r.left, p.left.label) || !usedLabel(r.right, p.right.label)) continue;
    Common c = commonPoints(p);
    if (c.obj.size() < 6) continue;
    common.push_back(std::move(c));
    used_pairs.push_back(p);
    r.pair_labels.push_back(p.left.label);
  }
  r.pairs_used = static_cast<int>(common.size());
  if (r.pairs_used < options.min_pairs) {
    r.problems.push_back(fmt::format("only {} pair(s) with the board found in both images; at least {} are needed",
                                     r.pairs_used, options.min_pairs));
    return r;
  }
  std::vector<std::size_t> all(common.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  const Joint j = solveJoint(common, all, r.left.camera, r.right.camera, options.refine_intrinsics, width, height);
  if (!j.ok) {
    r.problems.push_back(j.failure);
    return r;
  }
  r.ok = true;
  r.rms_px = j.rms;
  r.cam0 = j.cam0;
  r.cam1 = j.cam1;
  r.T_S0_S1 = j.T_S1_S0.inverse();
  r.baseline_m = r.T_S0_S1.translation().norm();

  // Epipolar error with F = K1^-T [t]x R K0^-1 (T_S1_S0 = (R, t)) on undistorted pixels.
  const Eigen::Matrix3d E = skew(j.T_S1_S0.translation()) * j.T_S1_S0.rotation();
  const Eigen::Matrix3d F = r.cam1.K().inverse().transpose() * E * r.cam0.K().inverse();
  double sse = 0.0;
  std::size_t n = 0;
  for (const Common& c : common)
    for (std::size_t m = 0; m < c.obj.size(); ++m) {
      Eigen::Vector3d x0, x1;
      if (!undistortPixel(r.cam0, {c.img0[m].x, c.img0[m].y}, &x0) ||
          !undistortPixel(r.cam1, {c.img1[m].x, c.img1[m].y}, &x1))
        continue;
      const Eigen::Vector3d l1 = F * x0, l0 = F.transpose() * x1;
      const double d1 = std::abs(x1.dot(l1)) / l1.head<2>().norm();
      const double d0 = std::abs(x0.dot(l0)) / l0.head<2>().norm();
      sse += d0 * d0 + d1 * d1;
      n += 2;
      r.epipolar_max_px = std::max({r.epipolar_max_px, d0, d1});
    }
  r.epipolar_rms_px = n ? std::sqrt(sse / static_cast<double>(n)) : 0.0;

  double s2 = 0.0;
  std::size_t nrows = 0;
  for (const StereoPair& p : used_pairs) {
    const std::vector<double> rows = rectifiedRowErrors(r.rig(), {p});
    double p2 = 0.0, pmax = 0.0;
    for (double e : rows) {
      p2 += e * e;
      pmax = std::max(pmax, e);
    }
    s2 += p2;
    nrows += rows.size();
    r.row_error_max_px = std::max(r.row_error_max_px, pmax);
    r.pair_row_error_rms_px.push_back(rows.empty() ? 0.0 : std::sqrt(p2 / static_cast<double>(rows.size())));
    r.pair_row_error_max_px.push_back(pmax);
  }
  r.row_error_rms_px = nrows ? std::sqrt(s2 / static_cast<double>(nrows)) : 0.0;

  if (options.subset_spread && common.size() >= 4) {
    for (std::size_t out = 0; out < common.size(); ++out) {
      std::vector<std::size_t> idx;
      for (std::size_t k = 0; k < common.size(); ++k)
        if (k != out) idx.push_back(k);
      const Joint s = solveJoint(common, idx, r.cam0, r.cam1, false, width, height);
      if (s.ok) r.subset_baselines_m.push_back(s.T_S1_S0.translation().norm());
    }
    if (!r.subset_baselines_m.empty()) {
      const auto [lo, hi] = std::minmax_element(r.subset_baselines_m.begin(), r.subset_baselines_m.end());
      r.baseline_spread_m = *hi - *lo;
      const double nn = static_cast<double>(r.subset_baselines_m.size());
      const double mean = std::accumulate(r.subset_baselines_m.begin(), r.subset_baselines_m.end(), 0.0) / nn;
      double ss = 0.0;
      for (double b : r.subset_baselines_m) ss += (b - mean) * (b - mean);
      r.baseline_std_m = std::sqrt((nn - 1.0) / nn * ss);
    }
  }

  for (const auto& pr : r.left.problems) r.problems.push_back("left camera: " + pr);
  for (const auto& pr : r.right.problems) r.problems.push_back("right camera: " + pr);
  if (r.pairs_used < options.recommended_pairs)
    r.problems.push_back(fmt::format("only {} pair(s) used; {} or more are recommended", r.pairs_used,
                                     options.recommended_pairs));
  if (r.rms_px > options.max_rms_px)
    r.problems.push_back(fmt::format("stereo RMS {:.3f} px is above {:.3f} px", r.rms_px, options.max_rms_px));
  if (r.row_error_rms_px > options.max_row_error_px)
    r.problems.push_back(fmt::format("rectified corners differ by {:.2f} px RMS in row (limit {:.2f} px)",
                                     r.row_error_rms_px, options.max_row_error_px));
  if (r.baseline_spread_m > options.max_baseline_spread_rel * r.baseline_m)
    r.problems.push_back(fmt::format("baseline varies by {:.2f} % between subsets of the pairs (limit {:.2f} %)",
                                     100.0 * r.baseline_spread_m / r.baseline_m,
                                     100.0 * options.max_baseline_spread_rel));
  r.trustworthy = r.problems.empty();
  return r;
}

}  // namespace agrivo::calib
