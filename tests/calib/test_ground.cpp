// Camera pose over the ground from boards lying on the ground, on simulated images of known
// T_BS: seed 000's forward-looking mono rig and seed 001's downward stereo rig.
#include <gtest/gtest.h>

#include "agrivo/calib/ground.h"
#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/scenario.h"
#include "sim_board.h"

namespace agrivo::calib {
namespace {

using test::boardAt;
using test::renderBoard;
using test::viewOf;

struct Placement {
  double x, y, yaw;
};

GroundBoardResult calibrateFromPlacements(const Camera& cam, const SE3d& T_BS_true, double square,
                                          const std::vector<Placement>& places, std::string* notes) {
  std::vector<GroundBoardView> views;
  BoardSpec spec;
  spec.square_m = square;
  DetectionOptions dopt;
  dopt.subpix_limit_to_spacing = true;
  std::uint64_t seed = 11;
  for (const Placement& p : places) {
    const cv::Mat img = renderBoard(cam, T_BS_true, boardAt(p.x, p.y, p.yaw, square), seed++);
    const BoardDetection d = detectBoard(viewOf(img), spec, dopt);
    if (!d.found) {
      ADD_FAILURE() << "board at " << p.x << "," << p.y << " not found: " << d.message;
      continue;
    }
    EXPECT_TRUE(d.orientation_known);
    views.push_back({makeView("board", d), boardOnGround(p.x, p.y, p.yaw)});
    *notes += " spacing ";
    *notes += std::to_string(d.min_spacing_px);
  }
  return calibrateGroundFromBoard(cam, views);
}

void expectPose(const GroundBoardResult& r, const SE3d& T_true) {
  const MountReport t = mountReport(T_true), e = r.mount;
  EXPECT_NEAR(e.height_m, t.height_m, 0.002);
  EXPECT_NEAR(rad2deg(e.pitch_down_rad), rad2deg(t.pitch_down_rad), 0.1);
  EXPECT_NEAR(rad2deg(e.tilt_from_down_rad), rad2deg(t.tilt_from_down_rad), 0.1);
  EXPECT_LT(rad2deg((T_true.inverse() * r.T_BS).rotationAngle()), 0.1);
  std::printf("height %.5f (true %.5f, std %.5f)  pitch %.4f (true %.4f)  roll %.4f (true %.4f)  yaw %.4f (true %.4f) "
              "deg  rotation error %.4f deg  x %.4f y %.4f (true %.4f %.4f)  rms %.3f px\n",
              e.height_m, t.height_m, r.std_dev(0), rad2deg(e.pitch_down_rad), rad2deg(t.pitch_down_rad),
              rad2deg(e.roll_rad), rad2deg(t.roll_rad), rad2deg(e.yaw_rad), rad2deg(t.yaw_rad),
              rad2deg((T_true.inverse() * r.T_BS).rotationAngle()), e.x_m, e.y_m, t.x_m, t.y_m, r.rms_px);
}

TEST(GroundFromBoard, Seed000MonoRig) {
  const sim::Rig rig = sim::monoRigSeed000();
  const Camera cam = rig.cameras[0].camera;
  // The true mounting differs from the nominal one a little (as a real one would).
  const SE3d T_true = cameraMountPose(0.2, 0.01, 0.9, deg2rad(20.0), deg2rad(1.5), deg2rad(-0.8));
  std::string notes;
  const GroundBoardResult r = calibrateFromPlacements(
      cam, T_true, 0.08, {{1.3, -0.32, kPi / 2}, {1.45, -0.55, kPi / 2 + 0.2}, {1.35, 0.05, kPi / 2 - 0.15}}, &notes);
  ASSERT_TRUE(r.ok) << (r.problems.empty() ? "" : r.problems[0]);
  expectPose(r, T_true);
  EXPECT_NEAR(rad2deg(r.mount.roll_rad), -0.8, 0.1);
  EXPECT_NEAR(rad2deg(r.mount.yaw_rad), 1.5, 0.1);
  EXPECT_TRUE(r.trustworthy) << (r.problems.empty() ? "" : r.problems[0]) << notes;
}

TEST(GroundFromBoard, OneViewIsEnoughButLessCertain) {
  const sim::Rig rig = sim::monoRigSeed000();
  const Camera cam = rig.cameras[0].camera;
  const SE3d T_true = rig.cameras[0].T_BS;
  std::string notes;
  const GroundBoardResult r = calibrateFromPlacements(cam, T_true, 0.08, {{1.3, -0.32, kPi / 2}}, &notes);
  ASSERT_TRUE(r.ok);
  expectPose(r, T_true);
  EXPECT_GT(r.std_dev(0), 0.0);
}

TEST(GroundFromBoard, Seed001DownwardCamera) {
  const sim::Rig rig = sim::downStereoRigSeed001(0.1);
  const Camera cam = rig.cameras[0].camera;
  const SE3d T_true = SE3d::fromRollPitchYaw(deg2rad(1.0), deg2rad(-2.0), 0.0) * rig.cameras[0].T_BS;
  std::string notes;
  const GroundBoardResult r = calibrateFromPlacements(
      cam, T_true, 0.03, {{0.10, 0.17, -kPi / 2}, {0.12, 0.15, -kPi / 2 + 0.2}, {0.06, 0.19, -kPi / 2 - 0.1}},
      &notes);
  ASSERT_TRUE(r.ok) << (r.problems.empty() ? "" : r.problems[0]);
  expectPose(r, T_true);
}

TEST(GroundFromBoard, WrongBoardPlaceIsNotTrustworthy) {
  const sim::Rig rig = sim::monoRigSeed000();
  const Camera cam = rig.cameras[0].camera;
  const SE3d T_true = rig.cameras[0].T_BS;
  BoardSpec spec;
  spec.square_m = 0.08;
  DetectionOptions dopt;
  dopt.subpix_limit_to_spacing = true;
  std::vector<GroundBoardView> views;
  const std::vector<Placement> places = {{1.3, -0.32, kPi / 2}, {1.45, -0.55, kPi / 2 + 0.2}};
  for (std::size_t k = 0; k < places.size(); ++k) {
    const cv::Mat img = renderBoard(cam, T_true, boardAt(places[k].x, places[k].y, places[k].yaw, 0.08), 5 + k);
    const BoardDetection d = detectBoard(viewOf(img), spec, dopt);
    ASSERT_TRUE(d.found);
    // The second board was measured 5 cm off.
    const double dx = k == 1 ? 0.05 : 0.0;
    views.push_back({makeView(std::to_string(k), d), boardOnGround(places[k].x + dx, places[k].y, places[k].yaw)});
  }
  const GroundBoardResult r = calibrateGroundFromBoard(cam, views);
  ASSERT_TRUE(r.ok);
  EXPECT_FALSE(r.trustworthy);
}

TEST(GroundFromStereo, DownwardRigHeightAndTiltFromDisparity) {
  sim::Rig rig = sim::downStereoRigSeed001(0.1);
  StereoRig nominal;
  nominal.cam0 = rig.cameras[0].camera;
  nominal.cam1 = rig.cameras[1].camera;
  nominal.T_B_S0 = rig.cameras[0].T_BS;
  nominal.T_B_S1 = rig.cameras[1].T_BS;
  // The true rig: tilted 2 deg (pitch) and 1 deg (roll) about cam0, 12 mm lower.
  const SE3d tilt = SE3d::fromRollPitchYaw(deg2rad(1.0), deg2rad(2.0), 0.0);
  SE3d T_B_S0 = nominal.T_B_S0;
  T_B_S0 = SE3d(tilt.rotation() * T_B_S0.rotation(), T_B_S0.translation() - Eigen::Vector3d(0, 0, 0.012));
  const SE3d T_B_S1 = T_B_S0 * nominal.T_S0_S1();
  auto scene = std::make_shared<sim::Scene>();
  scene->ground = std::make_shared<sim::Terrain>(sim::makeMaterial("lathe_dots", 4));
  sim::RenderOptions ro;
  sim::SensorOptions so;
  const sim::Renderer r0(scene, nominal.cam0, T_B_S0, ro), r1(scene, nominal.cam1, T_B_S1, ro);
  const cv::Mat i0 = sim::applySensor(r0.renderRadiance(SE3d(), 0), so, 1.0, 1);
  const cv::Mat i1 = sim::applySensor(r1.renderRadiance(SE3d(), 0), so, 1.0, 2);
  const StereoGroundResult g = groundFromStereo(nominal, viewOf(i0), viewOf(i1));
  ASSERT_TRUE(g.ok) << (g.problems.empty() ? "" : g.problems[0]);
  EXPECT_TRUE(g.trustworthy);
  EXPECT_NEAR(g.height_m, T_B_S0.translation().z(), 0.002);
  const MountReport t = mountReport(T_B_S0), e = mountReport(g.T_B_S0);
  EXPECT_NEAR(rad2deg(e.tilt_from_down_rad), rad2deg(t.tilt_from_down_rad), 0.1);
  EXPECT_LT(rad2deg((T_B_S0.inverse() * g.T_B_S0).rotationAngle()), 0.1);
  std::printf("stereo ground: height %.5f (true %.5f, std %.5f) tilt %.4f (true %.4f) deg rotation error %.4f deg "
              "inliers %.2f plane rms %.4f m, %d points\n",
              g.height_m, T_B_S0.translation().z(), g.height_std_m, rad2deg(e.tilt_from_down_rad),
              rad2deg(t.tilt_from_down_rad), rad2deg((T_B_S0.inverse() * g.T_B_S0).rotationAngle()), g.inlier_fraction,
              g.plane_rms_m, g.points);
}

}  // namespace
}  // namespace agrivo::calib
