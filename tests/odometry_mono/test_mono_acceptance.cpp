// Acceptance of the mono ground odometer (issue 4) on the simulated seed-000 scenarios, rendered
// in memory with the simulator's rig and noise: the default preset's end-point error as % of the
// path and its heading error at the end, against the limits. The seed preset runs on
// the same frames; its figures are printed and recorded beside the default's (no limit: the
// paper reports ~4 % over 3 m and ~8 deg over 180 deg). Label acceptance (Release only).
#include <gtest/gtest.h>

#include <cstdio>

#include "mono_sim_run.h"

namespace agrivo {
namespace {

struct Limit {
  const char* scenario;
  double max_end_percent;    ///< end-point error, % of the path (< 0: not checked)
  double max_heading_deg;    ///< |heading error| at the end (< 0: not checked)
};

void check(const Limit& l) {
  const auto fig = test::runMonoScenario(
      sim::namedScenario(l.scenario),
      {MonoGroundOptions::defaultPreset(), MonoGroundOptions::seedPreset()}, 2);
  const char* names[2] = {"default", "seed"};
  for (int i = 0; i < 2; ++i) {
    std::printf("%-30s %-8s path %.3f m  end %.2f mm = %.3f %%  heading %.3f deg  lost %d  %.3f ms/frame\n",
                l.scenario, names[i], fig[static_cast<std::size_t>(i)].path_m,
                1e3 * fig[static_cast<std::size_t>(i)].end_error_m, fig[static_cast<std::size_t>(i)].endPercent(),
                fig[static_cast<std::size_t>(i)].headingDeg(), fig[static_cast<std::size_t>(i)].lost,
                fig[static_cast<std::size_t>(i)].mean_ms);
    ::testing::Test::RecordProperty(std::string(names[i]) + "_end_percent",
                                    std::to_string(fig[static_cast<std::size_t>(i)].endPercent()));
    ::testing::Test::RecordProperty(std::string(names[i]) + "_heading_deg",
                                    std::to_string(fig[static_cast<std::size_t>(i)].headingDeg()));
  }
  const test::MonoRunFigures& d = fig[0];
  if (l.max_end_percent >= 0) {
    EXPECT_LE(d.endPercent(), l.max_end_percent) << l.scenario;
  }
  if (l.max_heading_deg >= 0) {
    EXPECT_LE(std::abs(d.headingDeg()), l.max_heading_deg) << l.scenario;
  }
  EXPECT_EQ(d.lost, 0) << l.scenario;
}

TEST(MonoAcceptance, StraightTape305) { check({"mono-straight-tape-3.05m", 0.3, -1}); }
TEST(MonoAcceptance, Spin180) { check({"mono-spin-180", -1, 0.3}); }
TEST(MonoAcceptance, Square15) { check({"mono-square-1.5m", 0.2, 0.2}); }
// Smooth concrete: the bird's-eye registration (float samples of the anti-aliased image);
// last measured 0.035 % (0.03-0.18 % over scenario seeds 1-4).
TEST(MonoAcceptance, StraightConcrete152) { check({"mono-straight-concrete-1.52m", 0.3, -1}); }
// The greenhouse aisle with the vehicle's shadow: noise-weighted LO-RANSAC that prefers the
// lowest plane; last measured 0.039 % (0.02-0.20 % over scenario seeds 1-4).
TEST(MonoAcceptance, Aisle3m) { check({"mono-aisle-3m", 0.5, -1}); }

// Sand (ripples) and gravel (stones) are height fields: each test, 139 frames rendered on 2
// threads and both presets run, takes 15-20 s alone. Last measured: sand 0.131 %, gravel 0.108 %.
TEST(MonoAcceptance, StraightSand152) { check({"mono-straight-sand-1.52m", 0.3, -1}); }
TEST(MonoAcceptance, StraightGravel152) { check({"mono-straight-gravel-1.52m", 0.3, -1}); }

}  // namespace
}  // namespace agrivo
