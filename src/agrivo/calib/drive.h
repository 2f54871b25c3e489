#pragma once
// Camera height and pitch from a short recorded drive straight ahead over a known distance,
// for the mono ground odometer (odometry/mono_ground.h).
//
// Method. On flat ground the mono odometer's ground points, and so its distances, scale
// exactly with the camera height it assumes: D(h) = D(h0) h / h0 for a fixed pitch. The pitch
// is not fixed by one distance; it is found as the one that makes the ground plane fit the
// image motion best: for each candidate pitch (around the nominal one, the range extended
// towards smaller residuals until the minimum lies inside it) the odometer is run over the
// drive and its mean fit residual (MonoGroundResult::rms_px, the RMS pixel residual of its
// planar fit) is recorded; a parabola through the five runs around the smallest residual gives
// the best pitch (kept at the nominal one when there is no clear minimum, which the result
// reports). A wrong pitch bends the ground's image motion away from any planar motion the
// odometer can fit (points far and near move at the wrong ratio), hence the residual. The
// odometer is then run once more with that pitch, and the height is scaled so that the measured
// displacement equals the known distance. The track's direction gives the yaw of the camera
// against the vehicle's forward axis (the vehicle drove straight along its x axis).
//
// Uncertainty of the height (1 sigma) combines, as independent relative errors:
//   - the known distance's tolerance (distance_std_m / distance_m);
//   - the odometer's own noise: sqrt(sum of its step variances along x) / distance;
//   - the pitch's uncertainty times the distance's sensitivity to pitch (d ln D / d pitch,
//     from the candidate runs).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/core/image_view.h"
#include "agrivo/core/time.h"
#include "agrivo/geometry/se3.h"
#include "agrivo/odometry/mono_ground.h"

namespace agrivo::calib {

/// Options of refineFromStraightDrive().
struct DriveOptions {
  double distance_m = 0.0;        ///< the known distance driven (m), > 0
  double distance_std_m = 0.005;  ///< its tolerance, 1 sigma (m)
  /// Pitch candidates are nominal + k step for k = -n .. n (rad). 0 candidates (n = 0): only
  /// the height is refined.
  double pitch_step_rad = 0.0087;  ///< 0.5 deg
  int pitch_candidates_each_side = 2;  ///< n
  /// The search is extended beyond +-n steps on the side of the smallest residual, up to
  /// this offset from the nominal pitch (rad), until the minimum lies inside. Default 5 deg.
  double max_pitch_offset_rad = 0.0873;
  /// The residual must rise by this fraction from its minimum to both neighbouring candidates
  /// for the pitch to count as observed (-).
  double min_residual_contrast = 0.05;
  bool refine_yaw = true;          ///< also set the yaw from the track's direction
  /// Odometer options (defaults: MonoGroundOptions::defaultPreset()).
  MonoGroundOptions odometer = MonoGroundOptions::defaultPreset();
  bool Check(std::string* why) const;
};

/// One odometer run with a candidate mounting.
struct DriveRun {
  double pitch_down_rad = 0.0;   ///< candidate pitch
  double height_m = 0.0;         ///< height the run assumed
  double displacement_m = 0.0;   ///< measured straight-line displacement (m)
  double lateral_m = 0.0;        ///< its component across the initial heading (m)
  double mean_rms_px = 0.0;      ///< mean fit residual of the tracked frames (px)
  double distance_var_m2 = 0.0;  ///< sum of the step variances along x (m^2)
  int frames_tracked = 0;        ///< frames with status kTracking
  int frames_lost = 0;           ///< frames with status kLost
};

/// Result of refineFromStraightDrive().
struct DriveResult {
  bool ok = false;
  bool trustworthy = false;
  std::vector<std::string> problems;
  SE3d T_BS;                   ///< refined camera pose (x, y, roll as nominal)
  double height_m = 0.0;       ///< refined height (m)
  double height_std_m = 0.0;   ///< its 1-sigma uncertainty (m)
  double pitch_down_rad = 0.0; ///< refined pitch (rad)
  double pitch_std_rad = 0.0;  ///< its uncertainty (rad); 0 when not observed
  bool pitch_observed = false; ///< the residual curve had a clear minimum
  double yaw_rad = 0.0;        ///< refined yaw (rad)
  double measured_before_m = 0.0;  ///< displacement with the nominal mounting (m)
  double measured_after_m = 0.0;   ///< displacement with the refined mounting (m)
  std::vector<DriveRun> runs;  ///< every run, candidates first, then the final one(s)
};

/// The images of the drive, fed in order: frame(k) returns image k and its stamp, or nothing
/// after the last one. Called once per odometer run (images may be decoded again each time).
using FrameSource = std::function<bool(std::size_t k, ImageViewU8* image, TimeNs* t_ns)>;

/// Runs the odometer over the drive with a mounting and summarises the run.
DriveRun runDrive(const Camera& camera, const SE3d& T_BS, const FrameSource& frames, const MonoGroundOptions& options);

/// Refines height, pitch (and yaw) of T_BS_nominal from a straight drive (see the file
/// comment). Throws InvalidArgument for invalid options or camera.
DriveResult refineFromStraightDrive(const Camera& camera, const SE3d& T_BS_nominal, const FrameSource& frames,
                                    const DriveOptions& options);

}  // namespace agrivo::calib
