// Acceptance on seed 001's simulated sequences (LABELS acceptance; the full eight-track table
// is bench/eval_stereo_down): one flat and one uneven lathe track, the dynamic 5 Hz test and the
// first 1.5 m of the field drive, default preset against the limits, seed preset
// reported beside it.
#include <gtest/gtest.h>

#include <cstdio>

#include "stereo_sim_run.h"

namespace agrivo {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

std::vector<test::StereoRun> runBoth(sim::Scenario sc, int max_frames = 0) {
  if (max_frames > 0) sc.max_frames = max_frames;
  const sim::SequenceSimulator simulator(sc);
  const StereoRig rig = test::rigOf(simulator);
  StereoDownOdometer def(rig), seed(rig, StereoDownOptions::seedPreset());
  test::MultiRunner r;
  r.odometers = {&def, &seed};
  simulator.run(r, 2);
  for (std::size_t k = 0; k < 2; ++k)
    std::printf("%-28s %-7s distance error %+.4f %%, end point %.4f %%, heading %+.3f deg, lost %d\n",
                sc.name.c_str(), k == 0 ? "default" : "seed", 100 * r.runs[k].distanceError(),
                100 * r.runs[k].endPointError(), r.runs[k].headingError() / kDeg, r.runs[k].lost());
  return r.runs;
}

TEST(StereoDownAcceptance, LatheFlatAndUneven) {
  // Issue 5: at most 0.1 % on every track (mean 0.05 %; the eight tracks are in
  // bench/eval_stereo_down). Measured (default / seed): soil flat -0.014 % / +0.24 %, sugar
  // beet with weeds uneven -0.017 % / -3.16 %.
  const auto flat = runBoth(sim::namedScenario("lathe-soil-flat"));
  EXPECT_LT(std::abs(flat[0].distanceError()), 0.001);
  EXPECT_EQ(flat[0].lost(), 0);
  const auto uneven = runBoth(sim::namedScenario("lathe-sugar-beet-weeds-uneven"));
  EXPECT_LT(std::abs(uneven[0].distanceError()), 0.001);
  EXPECT_LT(10 * std::abs(uneven[0].distanceError()), std::abs(uneven[1].distanceError()));
  EXPECT_EQ(uneven[0].lost(), 0);
}

TEST(StereoDownAcceptance, Dynamic5HzWithBlurAndMissingFrames) {
  // Issue 5: at most 0.05 % over 700 mm at 5 Hz with motion blur and three missing frames,
  // which must be detected and bridged. Measured: -0.036 % (seed -1.96 %), no frame lost.
  const auto runs = runBoth(sim::namedScenario("stereo-dynamic-5hz"));
  int skipped = 0;
  for (const auto& r : runs[0].results) skipped += r.frames_skipped;
  EXPECT_EQ(skipped, 3);
  EXPECT_EQ(runs[0].lost(), 0);
  EXPECT_LT(std::abs(runs[0].distanceError()), 0.0005);
}

TEST(StereoDownAcceptance, FieldDriveFirstMetreAndAHalf) {
  // Issue 5 (the whole 5 m drive, in bench/eval_stereo_down: end point 0.12 %, heading
  // +0.02 deg): end point at most 0.5 %, heading at most 0.5 deg. The first 1.5 m (91
  // frames at 30 Hz) keep the test's rendering short. Measured: end point 0.06 %, heading
  // +0.00 deg, no frame lost (seed 2.77 %, -4.6 deg).
  const auto runs = runBoth(sim::namedScenario("stereo-field-5m"), 91);
  EXPECT_LT(runs[0].endPointError(), 0.005);
  EXPECT_LT(std::abs(runs[0].headingError()), 0.5 * kDeg);
  EXPECT_LE(runs[0].lost(), 2);
}

// The mono mode's yaw from the windows' directions alone (mono_depth_free_yaw, default):
// over plants and up to ~100 mm of relief a fixed-height planar fit turns the windows'
// different heights into yaw; the depth-free fit does not. 300 mm of the lathe's uneven weeds
// track, which goes straight. Measured: +0.10 deg (depth-free) against -2.45 deg (planar fit).
TEST(StereoDownAcceptance, MonoYawIsNotBiasedByRelief) {
  sim::Scenario sc = sim::namedScenario("lathe-weeds-uneven");
  sc.max_frames = 31;
  const sim::SequenceSimulator simulator(sc);
  const StereoRig rig = test::rigOf(simulator);
  StereoDownOptions planar;
  planar.mono_depth_free_yaw = false;
  StereoDownOdometer free(rig.cam0, rig.T_B_S0), fixed(rig.cam0, rig.T_B_S0, planar);
  test::MultiRunner r;
  r.odometers = {&free, &fixed};
  simulator.run(r, 2);
  const auto& runs = r.runs;
  ASSERT_EQ(runs.size(), 2u);
  std::printf("heading error over %.3f m: depth-free %.3f deg, planar fit %.3f deg\n", runs[0].path_m,
              runs[0].headingError() / kDeg, runs[1].headingError() / kDeg);
  EXPECT_EQ(runs[0].lost(), 0);
  EXPECT_LT(std::abs(runs[0].headingError()), 0.5 * kDeg);
  EXPECT_LT(std::abs(runs[0].headingError()), std::abs(runs[1].headingError()));
}

}  // namespace
}  // namespace agrivo
