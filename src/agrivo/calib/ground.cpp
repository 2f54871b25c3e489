// Camera pose over the ground: from boards on the ground, and from stereo over flat ground.

#include "agrivo/calib/ground.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "agrivo/calib/cv_convert.h"
#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"

namespace agrivo::calib {

SE3d boardOnGround(double x, double y, double yaw, double z_top) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return SE3d(R, Eigen::Vector3d(x, y, z_top));
}

MountReport mountReport(const SE3d& T_BS) {
  MountReport m;
  m.x_m = T_BS.translation().x();
  m.y_m = T_BS.translation().y();
  m.height_m = T_BS.translation().z();
  const Eigen::Vector3d a = cameraMountAngles(T_BS);
  m.roll_rad = a.x();
  m.pitch_down_rad = a.y();
  m.yaw_rad = a.z();
  const Eigen::Vector3d axis_B = T_BS.rotation().col(2);
  m.tilt_from_down_rad = std::acos(std::clamp(-axis_B.z(), -1.0, 1.0));
  return m;
}

bool GroundBoardOptions::Check(std::string* why) const {
  if (max_iterations < 1 || !(max_rms_px > 0.0) || !(max_view_disagreement_m > 0.0) || !(max_height_std_m > 0.0)) {
    if (why) *why = "ground-board options out of range";
    return false;
  }
  return true;
}

bool StereoGroundOptions::Check(std::string* why) const {
  if (max_disparity_px < 0 || block_size < 1 || block_size % 2 == 0 || sample_step_px < 1 ||
      !(ransac_threshold_m > 0.0) || ransac_iterations < 1 || min_inlier_fraction < 0.0 || min_inlier_fraction > 1.0) {
    if (why) *why = "stereo-ground options out of range (block_size must be odd)";
    return false;
  }
  return true;
}

namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// Residuals (2 per point) of all views for camera pose T_BS.
Eigen::VectorXd residuals(const Camera& cam, const SE3d& T_BS, const std::vector<GroundBoardView>& views,
                          bool* all_valid) {
  std::size_t n = 0;
  for (const auto& v : views) n += v.view.image_points.size();
  Eigen::VectorXd r(static_cast<Eigen::Index>(2 * n));
  const SE3d T_SB = T_BS.inverse();
  Eigen::Index k = 0;
  *all_valid = true;
  for (const auto& v : views) {
    const SE3d T_S_board = T_SB * v.T_B_board;
    for (std::size_t m = 0; m < v.view.image_points.size(); ++m) {
      Eigen::Vector2d uv;
      if (!cam.project(T_S_board * v.view.object_points[m], &uv)) {
        *all_valid = false;
        uv = v.view.image_points[m] + Eigen::Vector2d(1e3, 1e3);
      }
      r.segment<2>(k) = uv - v.view.image_points[m];
      k += 2;
    }
  }
  return r;
}

Eigen::Vector4d mountVector(const SE3d& T) {
  const MountReport m = mountReport(T);
  return {m.height_m, m.pitch_down_rad, m.roll_rad, m.yaw_rad};
}

}  // namespace

GroundBoardResult calibrateGroundFromBoard(const Camera& camera, const std::vector<GroundBoardView>& views,
                                           const GroundBoardOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InvalidArgument(why);
  if (!camera.isValid(&why)) throw InvalidArgument("calibrateGroundFromBoard: camera: " + why);
  GroundBoardResult r;
  for (const auto& v : views) {
    if (v.view.image_points.size() != v.view.object_points.size())
      throw InvalidArgument("view " + v.view.label + ": image and object point counts differ");
    const auto T_S_board = solveBoardPose(camera, v.view);
    if (!T_S_board) {
      r.problems.push_back("view " + v.view.label + ": the board pose could not be solved");
      return r;
    }
    r.view_T_BS.push_back(v.T_B_board * T_S_board->inverse());
  }
  if (views.empty()) {
    r.problems.push_back("no board views");
    return r;
  }
  // Levenberg-Marquardt on T_BS exp(delta), numeric Jacobian (central differences).
  SE3d T = r.view_T_BS.front();
  bool valid = true;
  Eigen::VectorXd res = residuals(camera, T, views, &valid);
  double cost = res.squaredNorm();
  double lambda = 1e-3;
  Eigen::MatrixXd J(res.size(), 6);
  for (int it = 0; it < options.max_iterations; ++it) {
    for (int p = 0; p < 6; ++p) {
      Vector6d d = Vector6d::Zero();
      const double h = p < 3 ? 1e-6 : 1e-7;
      d(p) = h;
      bool v1 = true, v2 = true;
      J.col(p) = (residuals(camera, T * SE3d::exp(d), views, &v1) - residuals(camera, T * SE3d::exp(-d), views, &v2)) /
                 (2.0 * h);
    }
    const Eigen::Matrix<double, 6, 6> H = J.transpose() * J;
    const Vector6d g = J.transpose() * res;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::Matrix<double, 6, 6> A = H;
      A.diagonal() *= 1.0 + lambda;
      const Vector6d step = -A.ldlt().solve(g);
      const SE3d Tn = T * SE3d::exp(step);
      bool vn = true;
      const Eigen::VectorXd rn = residuals(camera, Tn, views, &vn);
      if (vn && rn.squaredNorm() < cost) {
        T = Tn;
        res = rn;
        const double old = cost;
        cost = rn.squaredNorm();
        lambda = std::max(1e-9, lambda * 0.3);
        improved = true;
        if (old - cost < 1e-12 * old) it = options.max_iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  r.ok = true;
  r.T_BS = T;
  r.mount = mountReport(T);
  const auto N = static_cast<double>(res.size());
  r.rms_px = std::sqrt(cost / (0.5 * N));
  Eigen::Index k = 0;
  for (const auto& v : views) {
    const auto n = static_cast<Eigen::Index>(2 * v.view.image_points.size());
    r.view_rms_px.push_back(n ? std::sqrt(res.segment(k, n).squaredNorm() / (0.5 * static_cast<double>(n))) : 0.0);
    k += n;
  }
  // Covariance and its propagation to height and angles.
  for (int p = 0; p < 6; ++p) {
    Vector6d d = Vector6d::Zero();
    const double h = p < 3 ? 1e-6 : 1e-7;
    d(p) = h;
    bool v1 = true, v2 = true;
    J.col(p) = (residuals(camera, T * SE3d::exp(d), views, &v1) - residuals(camera, T * SE3d::exp(-d), views, &v2)) / (2.0 * h);
  }
  const double dof = std::max(1.0, N - 6.0);
  const double sigma2 = cost / dof;
  const Eigen::Matrix<double, 6, 6> H = J.transpose() * J;
  r.covariance = sigma2 * H.inverse();
  Eigen::Matrix<double, 4, 6> G;
  for (int p = 0; p < 6; ++p) {
    Vector6d d = Vector6d::Zero();
    d(p) = 1e-7;
    Eigen::Vector4d diff = mountVector(T * SE3d::exp(d)) - mountVector(T * SE3d::exp(-d));
    diff(3) = normalizeAngle(diff(3));
    diff(2) = normalizeAngle(diff(2));
    G.col(p) = diff / 2e-7;
  }
  const Eigen::Matrix4d C = G * r.covariance * G.transpose();
  r.std_dev = C.diagonal().cwiseMax(0.0).cwiseSqrt();

  if (r.rms_px > options.max_rms_px)
    r.problems.push_back(fmt::format("reprojection RMS {:.3f} px is above {:.3f} px: wrong board place, board "
                                     "size or intrinsics?",
                                     r.rms_px, options.max_rms_px));
  for (std::size_t v = 0; v < views.size(); ++v) {
    const double dist = (r.view_T_BS[v].translation() - T.translation()).norm();
    if (dist > options.max_view_disagreement_m)
      r.problems.push_back(fmt::format("view {} alone puts the camera {:.1f} mm from the joint solution: "
                                       "is its board place right?",
                                       views[v].view.label, 1e3 * dist));
  }
  if (r.std_dev(0) > options.max_height_std_m)
    r.problems.push_back(fmt::format("height uncertain: std {:.1f} mm (limit {:.1f} mm); add views or a bigger board",
                                     1e3 * r.std_dev(0), 1e3 * options.max_height_std_m));
  r.trustworthy = r.problems.empty();
  return r;
}

StereoGroundResult groundFromStereo(const StereoRig& rig, const ImageViewU8& left, const ImageViewU8& right,
                                    const StereoGroundOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InvalidArgument(why);
  if (!rig.isValid(&why)) throw InvalidArgument("groundFromStereo: rig: " + why);
  if (left.width != rig.cam0.width || left.height != rig.cam0.height || right.width != rig.cam1.width ||
      right.height != rig.cam1.height)
    throw InvalidArgument("groundFromStereo: image sizes differ from the cameras'");
  StereoGroundResult r;
  const StereoRectification rect = rectifyStereo(rig);
  cv::Mat l0, l1;
  cv::remap(toMat(left), l0, rect.maps0.map_x, rect.maps0.map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(toMat(right), l1, rect.maps1.map_x, rect.maps1.map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  if (rect.vertical) {
    cv::rotate(l0, l0, cv::ROTATE_90_COUNTERCLOCKWISE);
    cv::rotate(l1, l1, cv::ROTATE_90_COUNTERCLOCKWISE);
  }
  int ndisp = options.max_disparity_px > 0 ? options.max_disparity_px : l0.cols / 4;
  ndisp = (ndisp + 15) / 16 * 16;
  const int bs = options.block_size;
  auto sgbm = cv::StereoSGBM::create(0, ndisp, bs, 8 * bs * bs, 32 * bs * bs, 1, 0, 10, 100, 1,
                                     cv::StereoSGBM::MODE_SGBM);
  cv::Mat disp16;
  sgbm->compute(l0, l1, disp16);
  // Triangulate in the rectified left frame R0: Z = f b / d, X = (u - cx) Z / f, Y = (v - cy) Z / f.
  const double f = rect.focal, b = rect.baseline;
  const double cx = rect.P0(0, 2), cy = rect.P0(1, 2);
  // For a vertical rig, the images were rotated: rotated (u', v') = (v, W - 1 - u).
  std::vector<Eigen::Vector3d> pts;
  for (int v = 0; v < disp16.rows; v += options.sample_step_px)
    for (int u = 0; u < disp16.cols; u += options.sample_step_px) {
      const short d16 = disp16.at<short>(v, u);
      if (d16 <= 0) continue;
      const double d = d16 / 16.0;
      double uu = u, vv = v;
      if (rect.vertical) {
        uu = l0.rows - 1 - v;  // original column
        vv = u;                // original row
      }
      const double Z = f * b / d;
      pts.emplace_back((uu - cx) * Z / f, (vv - cy) * Z / f, Z);
    }
  r.points = static_cast<int>(pts.size());
  if (pts.size() < 50) {
    r.problems.push_back(fmt::format("only {} disparities found: is there texture on the ground?", pts.size()));
    return r;
  }
  // RANSAC plane n . p = c, then least squares (smallest eigenvector) on the inliers.
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
  std::size_t best = 0;
  Eigen::Vector3d bn = Eigen::Vector3d::UnitZ();
  double bc = 0.0;
  for (int it = 0; it < options.ransac_iterations; ++it) {
    const Eigen::Vector3d& a = pts[pick(rng)];
    const Eigen::Vector3d& p1 = pts[pick(rng)];
    const Eigen::Vector3d& p2 = pts[pick(rng)];
    Eigen::Vector3d n = (p1 - a).cross(p2 - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    const double c = n.dot(a);
    std::size_t cnt = 0;
    for (const auto& p : pts) cnt += std::abs(n.dot(p) - c) < options.ransac_threshold_m;
    if (cnt > best) {
      best = cnt;
      bn = n;
      bc = c;
    }
  }
  Eigen::Vector3d n = bn;
  double c = bc;
  std::vector<Eigen::Vector3d> in;
  for (int round = 0; round < 3; ++round) {
    in.clear();
    for (const auto& p : pts)
      if (std::abs(n.dot(p) - c) < options.ransac_threshold_m) in.push_back(p);
    if (in.size() < 3) break;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : in) mean += p;
    mean /= static_cast<double>(in.size());
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (const auto& p : in) S += (p - mean) * (p - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
    n = es.eigenvectors().col(0);
    c = n.dot(mean);
  }
  if (c > 0.0) {  // normal towards the camera: n . p - c = -c > 0 at the optical centre
    n = -n;
    c = -c;
  }
  r.inlier_fraction = static_cast<double>(in.size()) / static_cast<double>(pts.size());
  double ss = 0.0;
  for (const auto& p : in) ss += (n.dot(p) - c) * (n.dot(p) - c);
  r.plane_rms_m = in.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(in.size()));
  r.height_std_m = in.empty() ? 0.0 : r.plane_rms_m / std::sqrt(static_cast<double>(in.size()));
  // From R0 to S0: p_S0 = R_R0_S0^T p_R0.
  r.n_S0 = rect.R_R0_S0.transpose() * n;
  r.height_m = -c;
  r.tilt_from_down_rad = std::acos(std::clamp(r.n_S0.dot(-Eigen::Vector3d::UnitZ()), -1.0, 1.0));
  // Align the nominal pose: R_align takes the measured up direction (in body coordinates per the
  // nominal rotation) onto z_B; the optical centre keeps its x, y and gets the measured height.
  const Eigen::Vector3d up_B = rig.T_B_S0.rotation() * r.n_S0;
  const Eigen::Matrix3d R_align = Eigen::Quaterniond::FromTwoVectors(up_B, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Vector3d t = rig.T_B_S0.translation();
  t.z() = r.height_m;
  r.T_B_S0 = SE3d(R_align * rig.T_B_S0.rotation(), t);
  r.T_B_S1 = r.T_B_S0 * rig.T_S0_S1();
  r.ok = true;
  if (r.inlier_fraction < options.min_inlier_fraction)
    r.problems.push_back(fmt::format("only {:.0f} % of the points lie on one plane: is the ground flat?",
                                     100.0 * r.inlier_fraction));
  r.trustworthy = r.problems.empty();
  return r;
}

}  // namespace agrivo::calib
