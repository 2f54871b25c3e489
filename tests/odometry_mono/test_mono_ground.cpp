// Quick tests of the mono ground odometer: options and their YAML, bad input, the behaviour on
// still, black and dropped frames, and short simulated drives against the simulator's truth.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/io/mono_ground_config.h"
#include "agrivo/io/sequence.h"
#include "agrivo/odometry/mono_ground.h"
#include "mono_sim_run.h"
#include "test_paths.h"

namespace agrivo {
namespace {

Camera seedCamera() { return Camera::pinhole(640, 480, 535.0, 535.0, 319.5, 239.5); }
SE3d seedMount() { return cameraMountPose(0.2, 0.0, 0.9, deg2rad(20.0)); }

ImageViewU8 view(const cv::Mat& m) {
  return ImageViewU8(m.data, m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step));
}

/// A textured test image: smoothed random blobs (seeded).
cv::Mat texture(int seed) {
  cv::Mat noise(480, 640, CV_8U);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat img;
  cv::GaussianBlur(noise, img, cv::Size(0, 0), 2.0);
  cv::normalize(img, img, 20, 230, cv::NORM_MINMAX);
  return img;
}

TEST(MonoGroundOptions, PresetsAreValidAndDiffer) {
  std::string why;
  EXPECT_TRUE(MonoGroundOptions::defaultPreset().isValid(&why)) << why;
  EXPECT_TRUE(MonoGroundOptions::seedPreset().isValid(&why)) << why;
  EXPECT_EQ(MonoGroundOptions::seedPreset().method, MonoGroundMethod::kSeed);
  EXPECT_EQ(MonoGroundOptions::defaultPreset().method, MonoGroundMethod::kKeyframe);
  const MonoGroundOptions s = MonoGroundOptions::seedPreset();
  EXPECT_EQ(s.seed_box_width_px, 151);
  EXPECT_EQ(s.seed_box_height_px, 31);
  EXPECT_DOUBLE_EQ(s.seed_box_row_px, 380.0);
  EXPECT_DOUBLE_EQ(s.seed_box_col_px, 320.0);
  EXPECT_EQ(s.seed_features, 5);
  EXPECT_EQ(s.seed_patch_px, 7);
  EXPECT_EQ(s.seed_search_px, 25);
  EXPECT_DOUBLE_EQ(s.seed_distance_change_m, 0.0025);
}

TEST(MonoGroundOptions, IsValidNamesTheField) {
  MonoGroundOptions o;
  o.patch_px = 10;
  std::string why;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("patch_px"), std::string::npos) << why;
  o = {};
  o.seed_search_px = 5;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("seed_search_px"), std::string::npos) << why;
  o = {};
  o.max_ground_range_m = -1.0;
  EXPECT_FALSE(o.isValid(&why));
  o = {};
  o.keyframe_min_inliers = 3;  // below min_inliers
  EXPECT_FALSE(o.isValid(&why));
  o = {};
  o.bev_corner_check_keyframes = 0;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("bev_corner_check_keyframes"), std::string::npos) << why;
}

TEST(MonoGroundConfig, YamlRoundTripsEveryField) {
  MonoGroundOptions o = MonoGroundOptions::seedPreset();
  o.grid_cols = 7;
  o.max_ground_range_m = 3.25;
  o.estimate_attitude = true;
  o.bev_enabled = false;
  o.bev_highpass_m = 0.2;
  o.seed_window_sigma_px = 1.5;
  o.klt_epsilon_px = 0.0123456789;
  o.coarse_start = true;
  o.coarse_forward_max_m = 3.5;
  o.coarse_yaw_step_rad = 0.004;
  o.bev_corner_check_keyframes = 7;
  const std::string yaml = monoGroundOptionsToYaml(o);
  const MonoGroundOptions back = parseMonoGroundOptions(yaml, "round.yaml", MonoGroundOptions{});
  EXPECT_EQ(monoGroundOptionsToYaml(back), yaml);
  EXPECT_EQ(back.method, MonoGroundMethod::kSeed);
  EXPECT_EQ(back.grid_cols, 7);
  EXPECT_DOUBLE_EQ(back.klt_epsilon_px, 0.0123456789);
  EXPECT_FALSE(back.bev_enabled);
  EXPECT_TRUE(back.coarse_start);
  EXPECT_DOUBLE_EQ(back.coarse_forward_max_m, 3.5);
  EXPECT_DOUBLE_EQ(back.coarse_yaw_step_rad, 0.004);
  EXPECT_EQ(back.bev_corner_check_keyframes, 7);
  // The default text also round-trips, and a partial file only overrides its keys.
  EXPECT_EQ(monoGroundOptionsToYaml(parseMonoGroundOptions(
                monoGroundOptionsToYaml(MonoGroundOptions{}), "d.yaml", o)),
            monoGroundOptionsToYaml(MonoGroundOptions{}));
  const MonoGroundOptions part = parseMonoGroundOptions("patch_px: 9\n", "p.yaml", o);
  EXPECT_EQ(part.patch_px, 9);
  EXPECT_EQ(part.grid_cols, 7);
}

TEST(MonoGroundConfig, BadFilesNameFileAndKey) {
  const auto dir = test::scratchDir("odometry_mono");
  const auto file = dir / "bad.yaml";
  {
    std::ofstream(file) << "patch_px: 11\nno_such_option: 3\n";
  }
  try {
    readMonoGroundOptions(file, MonoGroundOptions{});
    FAIL() << "no error for an unknown key";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_option"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    EXPECT_EQ(e.line(), 2);
  }
  try {
    parseMonoGroundOptions("grid_cols: many\n", "x.yaml", MonoGroundOptions{});
    FAIL() << "no error for a bad value";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("grid_cols"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parseMonoGroundOptions("method: magic\n", "m.yaml", MonoGroundOptions{}), IoError);
  EXPECT_THROW(parseMonoGroundOptions("patch_px: 4\n", "v.yaml", MonoGroundOptions{}), IoError);
  EXPECT_THROW(parseMonoGroundOptions("[1, 2]\n", "l.yaml", MonoGroundOptions{}), IoError);
  EXPECT_THROW(parseMonoGroundOptions("a: [\n", "broken.yaml", MonoGroundOptions{}), IoError);
  EXPECT_THROW(readMonoGroundOptions(dir / "missing.yaml", MonoGroundOptions{}), IoError);
}

TEST(MonoGroundOdometer, RejectsBadConstruction) {
  Camera bad = seedCamera();
  bad.fx = -1.0;
  EXPECT_THROW(MonoGroundOdometer(bad, seedMount()), InvalidArgument);
  // Looking up at the sky: the image's bottom row never meets the ground.
  EXPECT_THROW(MonoGroundOdometer(seedCamera(), cameraMountPose(0, 0, 0.9, deg2rad(-60.0))),
               InvalidArgument);
  EXPECT_THROW(MonoGroundOdometer(seedCamera(), cameraMountPose(0, 0, -0.5, deg2rad(20.0))),
               InvalidArgument);
  MonoGroundOptions o;
  o.patch_px = 2;
  EXPECT_THROW(MonoGroundOdometer(seedCamera(), seedMount(), o), InvalidArgument);
}

TEST(MonoGroundOdometer, RejectsBadImagesAndStamps) {
  MonoGroundOdometer odo(seedCamera(), seedMount());
  const cv::Mat wrong(300, 300, CV_8U, cv::Scalar(100));
  EXPECT_THROW(odo.process(view(wrong), 1), InvalidArgument);
  EXPECT_THROW(odo.process(ImageViewU8(), 1), InvalidArgument);
  const cv::Mat img = texture(1);
  odo.process(view(img), 100);
  EXPECT_THROW(odo.process(view(img), 100), InvalidArgument);
  // Half size (same aspect) is accepted: the camera is scaled.
  cv::Mat half;
  cv::resize(img, half, cv::Size(320, 240), 0, 0, cv::INTER_AREA);
  MonoGroundOdometer odo2(seedCamera(), seedMount());
  EXPECT_EQ(odo2.process(view(half), 1).status, TrackingStatus::kInitializing);
  EXPECT_EQ(odo2.process(view(half), 2).status, TrackingStatus::kTracking);
}

TEST(MonoGroundOdometer, StillImagesGiveNoMotionBothPresets) {
  for (const auto& opt : {MonoGroundOptions::defaultPreset(), MonoGroundOptions::seedPreset()}) {
    MonoGroundOdometer odo(seedCamera(), seedMount(), opt);
    const cv::Mat img = texture(2);
    const MonoGroundResult r0 = odo.process(view(img), 0);
    EXPECT_EQ(r0.status, TrackingStatus::kInitializing);
    EXPECT_TRUE(r0.keyframe);
    MonoGroundResult r;
    for (int k = 1; k <= 10; ++k) {
      r = odo.process(view(img), k * 100'000'000LL);
      EXPECT_EQ(r.status, TrackingStatus::kTracking) << toString(opt.method) << " " << r.message;
    }
    EXPECT_LT(r.pose_W_V.translation().norm(), 1e-4) << toString(opt.method);
    EXPECT_LT(std::abs(r.pose_W_V.theta()), 1e-4);
    EXPECT_GT(r.features_used, opt.method == MonoGroundMethod::kSeed ? 1 : 30);
    EXPECT_GT(r.quality, 0.5);
    EXPECT_TRUE(r.step_covariance.allFinite());
    EXPECT_LT(r.step_covariance(0, 0), 1e-4);
    EXPECT_EQ(r.frame_index, 10u);
  }
}

TEST(MonoGroundOdometer, BlackAndSaturatedFramesAreLostAndThePoseIsKept) {
  MonoGroundOdometer odo(seedCamera(), seedMount());
  const cv::Mat img = texture(3);
  const cv::Mat black(480, 640, CV_8U, cv::Scalar(0));
  const cv::Mat white(480, 640, CV_8U, cv::Scalar(255));
  const cv::Mat flat(480, 640, CV_8U, cv::Scalar(128));
  odo.process(view(img), 0);
  odo.process(view(img), 100'000'000);
  const cv::Mat* bad_frames[] = {&black, &white, &flat};
  for (int k = 0; k < 3; ++k) {
    const MonoGroundResult r = odo.process(view(*bad_frames[k]), 200'000'000 + 100'000'000LL * k);
    EXPECT_EQ(r.status, TrackingStatus::kLost);
    EXPECT_FALSE(r.message.empty());
    EXPECT_GT(r.step_covariance(0, 0), 1e3);
    EXPECT_DOUBLE_EQ(r.quality, 0.0);
  }
  // Recovery: the next good frame becomes the new reference (still lost: no step measured),
  // then tracking goes on with the pose kept (still at 0).
  const MonoGroundResult r1 = odo.process(view(img), 600'000'000);
  EXPECT_EQ(r1.status, TrackingStatus::kLost);
  EXPECT_TRUE(r1.keyframe);
  const MonoGroundResult r2 = odo.process(view(img), 700'000'000);
  EXPECT_EQ(r2.status, TrackingStatus::kTracking);
  EXPECT_LT(r2.pose_W_V.translation().norm(), 1e-4);
}

TEST(MonoGroundOdometer, ShortTapeDriveAndMarkBothPresets) {
  sim::Scenario sc = sim::namedScenario("mono-straight-tape-0.46m");
  sc.max_frames = 30;  // 0.32 m
  const auto fig = test::runMonoScenario(
      sc, {MonoGroundOptions::defaultPreset(), MonoGroundOptions::seedPreset()});
  ASSERT_EQ(fig.size(), 2u);
  EXPECT_NEAR(fig[0].path_m, 0.319, 0.005);
  EXPECT_EQ(fig[0].lost, 0);
  EXPECT_LT(fig[0].end_error_m, 0.001) << "default";    // 0.3 % of 0.32 m
  EXPECT_LT(std::abs(fig[0].headingDeg()), 0.05) << "default";
  // The paper's ~5 cm over 30 cm; whole-pixel matching makes it a matter of chance: 32-126 mm
  // over the scenario seeds 1-5 with the current renderer (seed 1, this one: 126 mm).
  EXPECT_LT(fig[1].end_error_m, 0.15) << "seed";
}

TEST(MonoGroundOdometer, DroppedFramesAreBridgedByThePrediction) {
  sim::Scenario sc = sim::namedScenario("mono-straight-tape-0.46m");
  sc.max_frames = 30;
  // Frames 10-12 and 20-21 never reach the odometer.
  const auto fig = test::runMonoScenario(sc, {MonoGroundOptions::defaultPreset()}, 2,
                                         [](std::size_t k) { return !(k >= 10 && k <= 12) && !(k >= 20 && k <= 21); });
  EXPECT_EQ(fig[0].skipped, 5);
  EXPECT_EQ(fig[0].lost, 0);
  EXPECT_LT(fig[0].end_error_m, 0.001);
}

TEST(MonoGroundOdometer, MarkCountsDistanceAndAngle) {
  sim::Scenario sc = sim::namedScenario("mono-spin-10");
  sc.max_frames = 21;  // 6 deg clockwise
  const sim::SequenceSimulator simu(sc);
  const auto cal = simu.writtenCalibrations().at(0);
  MonoGroundOdometer odo(cal.camera, cal.T_BS);
  for (std::size_t k = 0; k < simu.frameCount(); ++k) {
    const cv::Mat img = simu.renderFrame(k).at(0);
    odo.process(view(img), simu.frameStamp(k));
    if (k == 10) odo.mark();
  }
  EXPECT_NEAR(odo.sinceMark().angle(), -deg2rad(3.0), deg2rad(0.05));
  EXPECT_LT(odo.sinceMark().displacement(), 0.002);
  odo.reset();
  const cv::Mat img = simu.renderFrame(0).at(0);
  const MonoGroundResult r = odo.process(view(img), simu.frameStamp(30));
  EXPECT_EQ(r.status, TrackingStatus::kInitializing);
  EXPECT_LT(r.pose_W_V.translation().norm(), 1e-12);
}

// The greenhouse aisle: most corners lie on the benches (faces, plants) and the vehicle's shadow
// moves with the camera. A band of a bench face looks like ground at a higher level moving
// faster (up to 40 % here); the fit must keep to the floor (noise-weighted LO-RANSAC, lowest
// plane). The first 60 frames (0.65 m): 0.08 %; the isotropic-threshold fit of the earlier
// default (noise_weighted_fit: false) ends 2.5 % long here.
TEST(MonoGroundOdometer, AisleBenchesDoNotCarryTheFit) {
  sim::Scenario sc = sim::namedScenario("mono-aisle-3m");
  sc.max_frames = 60;
  const auto fig = test::runMonoScenario(sc, {MonoGroundOptions::defaultPreset()});
  EXPECT_EQ(fig[0].lost, 0);
  EXPECT_LT(fig[0].endPercent(), 0.5);
  EXPECT_LT(std::abs(fig[0].headingDeg()), 0.1);
}

TEST(MonoGroundOdometer, TexturePoorSandUsesTheBirdsEyeRegistration) {
  sim::Scenario sc = sim::namedScenario("mono-straight-sand-0.46m");
  sc.max_frames = 12;  // sand renders slowly (relief)
  MonoGroundOptions no_bev;
  no_bev.bev_enabled = false;
  const auto fig = test::runMonoScenario(sc, {MonoGroundOptions::defaultPreset(), no_bev});
  EXPECT_EQ(fig[0].lost, 0);
  EXPECT_LT(fig[0].end_error_m, 0.003);
  // Without it the weak corners lose track or drift far more.
  EXPECT_TRUE(fig[1].lost > 0 || fig[1].end_error_m > 3 * fig[0].end_error_m);
}

}  // namespace
}  // namespace agrivo

namespace agrivo {
namespace {

// The real EuRoC still sequence (V1_01_easy, first 20 frames, the MAV standing on the floor,
// ground truth moving < 3 mm): the mono odometer on cam0 must report under 5 mm of motion.
// EuRoC's T_BS is relative to the IMU, not to the ground, so the camera is mounted on the
// ground frame by an assumed, plausible height and tilt (0.15 m, 10 deg down, read off the
// image: the floor fills its lower half); a still scene gives no motion whatever the mounting,
// and the assumed height sets the scale of any spurious motion.
TEST(MonoGroundRealData, EurocStillReportsNoMotion) {
  const auto root = test::sharedData() / "euroc-v101-still";
  if (!std::filesystem::exists(root)) GTEST_SKIP() << "no " << root;
  SequenceOptions so;
  so.stereo = false;
  auto seq = openSequence(root, so);
  ASSERT_EQ(seq->info().cameras.size(), 1u);
  const Camera cam = seq->info().cameras[0].camera;
  const SE3d T_BS = cameraMountPose(0.0, 0.0, 0.15, deg2rad(10.0));
  for (const auto& opt : {MonoGroundOptions::defaultPreset(), MonoGroundOptions::seedPreset()}) {
    auto s = openSequence(root, so);
    MonoGroundOdometer odo(cam, T_BS, opt);
    int frames = 0, lost = 0;
    double path = 0.0;
    MonoGroundResult r;
    while (auto f = s->next()) {
      r = odo.process(view(f->left), f->t_ns);
      ++frames;
      lost += r.status == TrackingStatus::kLost ? 1 : 0;
      path += r.step.translation().norm();
    }
    EXPECT_EQ(frames, 20);
    EXPECT_EQ(lost, 0) << toString(opt.method);
    EXPECT_LT(r.pose_W_V.translation().norm(), 0.005) << toString(opt.method);
    EXPECT_LT(path, 0.005) << toString(opt.method);
    // The default also keeps its heading (the seed's whole-pixel pairs drift ~0.6 deg here).
    if (opt.method == MonoGroundMethod::kKeyframe) {
      EXPECT_LT(std::abs(rad2deg(r.pose_W_V.theta())), 0.1);
    }
  }
}

}  // namespace
}  // namespace agrivo
