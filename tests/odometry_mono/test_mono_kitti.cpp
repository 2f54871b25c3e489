// Real-data check of the mono ground odometer on KITTI (issue 4): the camera's height and tilt
// over the road are fitted on KITTI 06 pair 12->13 against its ground truth
// (calib::fitGroundFromPair), then MonoGroundOdometer (default preset plus the options a car
// needs, below) measures 06 435->436 (cam0, another street) and 13->14 (the colour camera cam2,
// 6.6 cm beside cam0, converted to gray): frame-to-frame translation within 3 % of the ground
// truth's, heading change within 0.1 deg. Data: ../shared/data/kitti/06-frame-pairs (SOURCE.txt);
// skipped when missing. The data access is shared with tests/calib/test_calib_kitti.cpp (tests/kitti_data.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "agrivo/calib/ground.h"
#include "agrivo/calib/ground_pair.h"
#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/trajectory_io.h"
#include "agrivo/odometry/mono_ground.h"
#include "kitti_data.h"
#include "test_paths.h"

namespace agrivo {
namespace {

namespace fs = std::filesystem;

using test::kitti::Pair;
using test::kitti::view;

struct KittiData {
  bool ok = false;
  Camera cam06;
  std::vector<Pair> seq06;  // 12->13 (fit), 435->436 (gray), 13->14 (colour camera, as gray)
};

const KittiData& data() {
  static const KittiData d = [] {
    KittiData k;
    k.cam06 = test::kitti::camera06();
    k.seq06 = test::kitti::seq06Pairs();
    if (k.seq06.empty()) return k;
    k.ok = true;
    return k;
  }();
  return d;
}

#define SKIP_WITHOUT_DATA()                                                                              \
  if (!data().ok) GTEST_SKIP() << "KITTI frames not found under " << test::sharedData() / "kitti"

/// The default preset plus what a car's camera needs (documented in docs/odometry_mono.md):
/// ground up to 20 m ahead (the calibration's road window; the default 2.5 m is a robot's
/// camera 0.9 m up), speeds up to 20 m/s (default 2), the coarse start, since a pair has no
/// motion to predict from (forward 0-2.5 m: KITTI moves ~1 m a frame; heading +-2 deg), a finer
/// feature grid and a larger tracking-error floor (below).
MonoGroundOptions kittiOptions() {
  MonoGroundOptions o = MonoGroundOptions::defaultPreset();
  o.max_ground_range_m = 20.0;
  o.max_speed_mps = 20.0;
  o.coarse_start = true;
  o.coarse_forward_min_m = 0.0;
  o.coarse_forward_max_m = 2.5;
  o.coarse_forward_step_m = 0.05;
  o.coarse_yaw_max_rad = deg2rad(2.0);
  o.coarse_yaw_step_rad = 0.0025;
  // A car's road view: the 12 x 8 grid leaves ~47 corners, half of them on cars and walls,
  // too few for a safe consensus; 24 x 16 gives ~170. The road is not an exact plane and the
  // rectified model errs by tenths of a pixel over 20 m, so the tracking-error floor is 0.3 px
  // (default 0.08 px, a simulated floor): with 0.08 px only a quarter of the road's tracks are
  // inliers and the fit is unstable; 0.25-0.5 px give the same figures within 0.3 %.
  o.grid_cols = 24;
  o.grid_rows = 16;
  o.tracking_noise_floor_px = 0.3;
  return o;
}

struct Measured {
  bool ok = false;
  double trans_err = 0.0;    // |t - t_gt| / |t_gt|
  double heading_err = 0.0;  // rad
};

Measured runPair(const Camera& cam, const SE3d& T_BS, const Pair& p) {
  MonoGroundOdometer odo(cam, T_BS, kittiOptions());
  odo.process(view(p.a), 0);
  const MonoGroundResult r = odo.process(view(p.b), 100'000'000);  // KITTI: 10 Hz
  const SE2d gt = calib::planarMotionFromCamera(T_BS, p.T_c0_c1);
  Measured m;
  m.ok = r.status == TrackingStatus::kTracking;
  m.trans_err = (r.step.translation() - gt.translation()).norm() / gt.translation().norm();
  m.heading_err = normalizeAngle(r.step.theta() - gt.theta());
  std::printf("  %-24s gt (%.4f, %+.4f) m %+.4f deg | odometer (%.4f, %+.4f) m %+.4f deg, %s, %d used of %d "
              "tracked, rms %.3f px, %.1f ms | translation error %.2f %%, heading error %+.4f deg%s%s\n",
              p.name.c_str(), gt.x(), gt.y(), rad2deg(gt.theta()), r.step.x(), r.step.y(), rad2deg(r.step.theta()),
              m.ok ? "tracking" : "LOST", r.features_used, r.features_tracked, r.rms_px, r.time_ms,
              100.0 * m.trans_err, rad2deg(m.heading_err), r.message.empty() ? "" : " - ", r.message.c_str());
  std::fflush(stdout);
  return m;
}

constexpr double kMaxTranslationError = 0.03;        // issue 4: 3 % of the ground truth's
constexpr double kMaxHeadingErrorRad = deg2rad(0.1);  // issue 4: 0.1 deg

TEST(MonoKitti, Seq06FitOnOnePairOdometerOnTheOthers) {
  SKIP_WITHOUT_DATA();
  const KittiData& d = data();
  const Pair& f = d.seq06[0];
  const calib::GroundPairFit fit = calib::fitGroundFromPair(d.cam06, cameraMountPose(0.0, 0.0, 1.65, 0.0),
                                                            view(f.a), view(f.b), f.T_c0_c1);
  std::printf("mounting fitted on 06 12->13: height %.4f m, pitch down %.3f deg, roll %+.3f deg\n", fit.height_m,
              rad2deg(fit.pitch_down_rad), rad2deg(fit.roll_rad));
  ASSERT_TRUE(fit.ok);
  for (std::size_t i = 1; i < d.seq06.size(); ++i) {
    const Measured m = runPair(d.cam06, fit.T_BS, d.seq06[i]);
    ASSERT_TRUE(m.ok) << d.seq06[i].name;
    EXPECT_LT(m.trans_err, kMaxTranslationError) << d.seq06[i].name;
    EXPECT_LT(std::abs(m.heading_err), kMaxHeadingErrorRad) << d.seq06[i].name;
  }
}

}  // namespace
}  // namespace agrivo
