// Height and pitch from a straight drive of known length (drive.h).

#include "agrivo/calib/drive.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "agrivo/calib/ground.h"
#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"

namespace agrivo::calib {

bool DriveOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (!(distance_m > 0.0) || !std::isfinite(distance_m)) return fail("the known distance must be positive");
  if (!(distance_std_m >= 0.0)) return fail("the distance tolerance must not be negative");
  if (pitch_candidates_each_side < 0 || !(pitch_step_rad >= 0.0)) return fail("pitch candidates out of range");
  if (pitch_candidates_each_side > 0 && !(pitch_step_rad > 0.0)) return fail("pitch step must be positive");
  if (!(min_residual_contrast >= 0.0)) return fail("min_residual_contrast must not be negative");
  if (!(max_pitch_offset_rad >= 0.0)) return fail("max_pitch_offset_rad must not be negative");
  return odometer.isValid(why);
}

DriveRun runDrive(const Camera& camera, const SE3d& T_BS, const FrameSource& frames, const MonoGroundOptions& options) {
  DriveRun run;
  const MountReport m = mountReport(T_BS);
  run.pitch_down_rad = m.pitch_down_rad;
  run.height_m = m.height_m;
  MonoGroundOdometer odo(camera, T_BS, options);
  ImageViewU8 img;
  TimeNs t = 0;
  SE2d last;
  double rms_sum = 0.0;
  for (std::size_t k = 0; frames(k, &img, &t); ++k) {
    const MonoGroundResult r = odo.process(img, t);
    last = r.pose_W_V;
    if (r.status == TrackingStatus::kTracking) {
      ++run.frames_tracked;
      rms_sum += r.rms_px;
      run.distance_var_m2 += r.step_covariance(0, 0) < 1e5 ? r.step_covariance(0, 0) : 0.0;
    } else if (r.status == TrackingStatus::kLost) {
      ++run.frames_lost;
    }
  }
  run.displacement_m = std::hypot(last.x(), last.y());
  run.lateral_m = last.y();
  run.mean_rms_px = run.frames_tracked ? rms_sum / run.frames_tracked : 0.0;
  return run;
}

namespace {

SE3d withPitchAndHeight(const SE3d& T, double pitch_down, double height, double yaw) {
  const MountReport m = mountReport(T);
  return cameraMountPose(m.x_m, m.y_m, height, pitch_down, yaw, m.roll_rad);
}

}  // namespace

DriveResult refineFromStraightDrive(const Camera& camera, const SE3d& T_BS_nominal, const FrameSource& frames,
                                    const DriveOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw InvalidArgument("drive calibration: " + why);
  if (!camera.isValid(&why)) throw InvalidArgument("drive calibration: camera: " + why);
  DriveResult r;
  const MountReport nom = mountReport(T_BS_nominal);
  const int n = options.pitch_candidates_each_side;
  // Candidate runs, by offset index k (pitch = nominal + k step), extended on the side of the
  // smallest residual until the minimum lies inside the range (at most max_pitch_offset_rad).
  std::map<int, DriveRun> runs;
  auto runAt = [&](int k) -> const DriveRun& {
    auto it = runs.find(k);
    if (it != runs.end()) return it->second;
    const double p = nom.pitch_down_rad + k * options.pitch_step_rad;
    DriveRun run = runDrive(camera, withPitchAndHeight(T_BS_nominal, p, nom.height_m, nom.yaw_rad), frames,
                            options.odometer);
    r.runs.push_back(run);
    return runs.emplace(k, std::move(run)).first->second;
  };
  auto usable = [](const DriveRun& run) { return run.frames_tracked >= 3 && run.displacement_m > 0.0; };
  r.measured_before_m = runAt(0).displacement_m;
  if (!usable(runs.at(0))) {
    r.problems.push_back("the odometer tracked (almost) no frame of the drive with the nominal mounting");
    return r;
  }
  double pitch = nom.pitch_down_rad;
  double dlnD_dpitch = 0.0;
  if (n > 0) {
    const int k_max = std::max(n, static_cast<int>(std::floor(options.max_pitch_offset_rad / options.pitch_step_rad)));
    int lo = -n, hi = n;
    for (int k = lo; k <= hi; ++k) runAt(k);
    for (;;) {
      int best = 0;
      double best_res = std::numeric_limits<double>::infinity();
      for (int k = lo; k <= hi; ++k)
        if (usable(runs.at(k)) && runs.at(k).mean_rms_px < best_res) {
          best_res = runs.at(k).mean_rms_px;
          best = k;
        }
      if (best == lo && lo > -k_max) {
        runAt(--lo);
      } else if (best == hi && hi < k_max) {
        runAt(++hi);
      } else {
        // Parabola through the (up to) five runs around the minimum.
        std::vector<double> x, y, lnD;
        for (int k = std::max(lo, best - 2); k <= std::min(hi, best + 2); ++k)
          if (usable(runs.at(k))) {
            x.push_back(k * options.pitch_step_rad);
            y.push_back(runs.at(k).mean_rms_px);
            lnD.push_back(std::log(runs.at(k).displacement_m));
          }
        const bool inside = best > lo && best < hi;
        if (x.size() >= 3 && inside) {
          Eigen::MatrixXd A(static_cast<Eigen::Index>(x.size()), 3);
          Eigen::VectorXd b(A.rows()), bd(A.rows());
          for (std::size_t i = 0; i < x.size(); ++i) {
            A.row(static_cast<Eigen::Index>(i)) << 1.0, x[i], x[i] * x[i];
            b(static_cast<Eigen::Index>(i)) = y[i];
            bd(static_cast<Eigen::Index>(i)) = lnD[i];
          }
          const Eigen::Vector3d c = A.colPivHouseholderQr().solve(b);
          const Eigen::Vector3d cd = A.colPivHouseholderQr().solve(bd);
          const double ends = std::min(runs.at(best - 1).mean_rms_px, runs.at(best + 1).mean_rms_px);
          if (c(2) > 0.0 && ends > (1.0 + options.min_residual_contrast) * best_res) {
            const double xv = std::clamp(-c(1) / (2.0 * c(2)), x.front(), x.back());
            pitch = nom.pitch_down_rad + xv;
            r.pitch_observed = true;
            // Standard error of the vertex from the coefficients' covariance (scatter of the
            // residuals about the parabola; at least 1 % of the step when the fit is exact).
            const Eigen::VectorXd e = A * c - b;
            const double dof = std::max(1.0, static_cast<double>(x.size()) - 3.0);
            const Eigen::Matrix3d cov = (e.squaredNorm() / dof) * (A.transpose() * A).inverse();
            const Eigen::Vector3d g(0.0, -1.0 / (2.0 * c(2)), c(1) / (2.0 * c(2) * c(2)));
            r.pitch_std_rad = std::max(0.01 * options.pitch_step_rad, std::sqrt(std::max(0.0, g.dot(cov * g))));
            // Model error: the residual curve is not exactly a parabola; the vertex of the three
            // runs nearest the minimum differs from that of all five by about that much.
            const double x1 = best * options.pitch_step_rad;
            const double x2 = (best + 1) * options.pitch_step_rad;
            const double y0 = runs.at(best - 1).mean_rms_px, y2 = runs.at(best + 1).mean_rms_px;
            const double denom = y0 - 2.0 * best_res + y2;
            if (denom > 0.0) {
              const double v3 = x1 + 0.5 * (x2 - x1) * (y0 - y2) / denom;
              r.pitch_std_rad = std::max(r.pitch_std_rad, std::abs(v3 - xv));
            }
            dlnD_dpitch = cd(1) + 2.0 * cd(2) * xv;
          }
        }
        if (!r.pitch_observed)
          r.problems.push_back(
              "the pitch is not observable from this drive (the odometer's residual has no clear minimum within "
              "the searched range); the nominal pitch was kept");
        break;
      }
    }
  }
  // Final run at the chosen pitch, then scale the height to the known distance.
  const DriveRun fin = runDrive(camera, withPitchAndHeight(T_BS_nominal, pitch, nom.height_m, nom.yaw_rad), frames,
                                options.odometer);
  r.runs.push_back(fin);
  if (!(fin.displacement_m > 0.0) || fin.frames_tracked < 3) {
    r.problems.push_back("the odometer did not measure the drive with the refined pitch");
    return r;
  }
  r.ok = true;
  r.pitch_down_rad = pitch;
  r.height_m = nom.height_m * options.distance_m / fin.displacement_m;
  // Yaw: the drive was straight along body x; a measured track at angle phi means the camera's
  // yaw is off by -phi.
  r.yaw_rad = nom.yaw_rad;
  if (options.refine_yaw) {
    const double phi = std::atan2(fin.lateral_m, std::sqrt(std::max(0.0, fin.displacement_m * fin.displacement_m -
                                                                          fin.lateral_m * fin.lateral_m)));
    r.yaw_rad = normalizeAngle(nom.yaw_rad - phi);
  }
  r.T_BS = withPitchAndHeight(T_BS_nominal, r.pitch_down_rad, r.height_m, r.yaw_rad);
  const double rel_distance = options.distance_std_m / options.distance_m;
  const double rel_odo = std::sqrt(fin.distance_var_m2) / options.distance_m;
  const double rel_pitch = std::abs(dlnD_dpitch) * r.pitch_std_rad;
  r.height_std_m = r.height_m * std::sqrt(rel_distance * rel_distance + rel_odo * rel_odo + rel_pitch * rel_pitch);
  // Check run with the refined mounting.
  const DriveRun check = runDrive(camera, r.T_BS, frames, options.odometer);
  r.runs.push_back(check);
  r.measured_after_m = check.displacement_m;
  const double off = std::abs(check.displacement_m - options.distance_m) / options.distance_m;
  if (off > 0.003)
    r.problems.push_back(fmt::format("with the refined mounting the odometer measures {:.4f} m instead of {:.4f} m "
                                     "({:.2f} %)",
                                     check.displacement_m, options.distance_m, 100.0 * off));
  if (fin.frames_lost > fin.frames_tracked / 10)
    r.problems.push_back(fmt::format("the odometer lost track in {} of {} frames", fin.frames_lost,
                                     fin.frames_lost + fin.frames_tracked));
  r.trustworthy = r.problems.empty();
  return r;
}

}  // namespace agrivo::calib
