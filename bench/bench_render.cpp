// Rendering speed of the simulator (issue: 640x480 with 2x2 super-sampling in under 20 ms on
// one core over flat ground, under 100 ms over a height field). Each benchmark renders the
// same camera moving along a straight line so tiles are generated as in a real sequence;
// the first frames (cold tile cache) are rendered before timing starts.
#include <benchmark/benchmark.h>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/analytic_material.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/renderer.h"

namespace {
using namespace agrivo;
using namespace agrivo::sim;

Camera camera640(double f) {
  Camera c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = f;
  c.cx = 319.5;
  c.cy = 239.5;
  return c;
}

enum Rig { kDown = 0, kMono = 1 };

void renderLoop(benchmark::State& state, MaterialPtr material, Rig rig, int threads, bool moving = true,
                bool raster_ground = true, bool packet_march = true) {
  auto scene = std::make_shared<Scene>();
  scene->ground = std::make_shared<Terrain>(material);
  RenderOptions opt;
  opt.threads = threads;
  opt.raster_ground = raster_ground;
  opt.packet_march = packet_march;
  const Camera cam = rig == kDown ? camera640(574.0) : camera640(535.0);
  const SE3d T_BS = rig == kDown ? cameraMountPose(0, 0, 0.453, kPi / 2) : cameraMountPose(0.2, 0, 0.9, deg2rad(20));
  Renderer r(scene, cam, T_BS, opt);
  const double step = !moving ? 0.0 : rig == kDown ? 0.01 : 0.011;
  int k = 0;
  for (int i = 0; i < 2; ++i, ++k) r.renderRadiance(SE3d::fromYaw(0.0, {k * step, 0, 0}), 0);
  for (auto _ : state) {
    scene->ground->beginEpoch();
    cv::Mat img = r.renderRadiance(SE3d::fromYaw(0.0, {k * step, 0, 0}), 0);
    benchmark::DoNotOptimize(img.data);
    ++k;
  }
  state.counters["tiles"] = static_cast<double>(scene->ground->cachedTiles());
}

void BM_FlatAnalytic(benchmark::State& s) {
  renderLoop(s, std::make_shared<AnalyticMaterial>(AnalyticMaterialParams::randomTexture(1)),
             static_cast<Rig>(s.range(0)), static_cast<int>(s.range(1)));
}
void BM_Flat(benchmark::State& s, const char* name) {
  renderLoop(s, makeMaterial(name, 1), static_cast<Rig>(s.range(0)), static_cast<int>(s.range(1)));
}
BENCHMARK(BM_FlatAnalytic)->ArgsProduct({{kDown, kMono}, {1}})->Unit(benchmark::kMillisecond);
// The same with the camera standing still: rendering alone, no new tiles to generate.
void BM_FlatAnalyticStatic(benchmark::State& s) {
  renderLoop(s, std::make_shared<AnalyticMaterial>(AnalyticMaterialParams::randomTexture(1)),
             static_cast<Rig>(s.range(0)), 1, false);
}
BENCHMARK(BM_FlatAnalyticStatic)->ArgsProduct({{kDown, kMono}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Flat, tape_floor, "tape_floor")->ArgsProduct({{kMono}, {1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Flat, concrete, "concrete")->ArgsProduct({{kMono}, {1}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Flat, lathe_dots, "lathe_dots")->ArgsProduct({{kDown}, {1}})->Unit(benchmark::kMillisecond);
// Height fields.
BENCHMARK_CAPTURE(BM_Flat, soil, "soil")->ArgsProduct({{kDown, kMono}, {1}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Flat, sugar_beet_weeds_uneven, "sugar_beet_weeds_uneven")
    ->ArgsProduct({{kDown}, {1, 2}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Flat, sugar_beet, "sugar_beet")->ArgsProduct({{kMono}, {1}})->Unit(benchmark::kMillisecond);
// Seed 000's sand (ripples) and gravel (stones) floors seen by its tilted camera.
BENCHMARK_CAPTURE(BM_Flat, sand, "sand")->ArgsProduct({{kMono}, {1}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Flat, gravel, "gravel")->ArgsProduct({{kMono}, {1}})->Unit(benchmark::kMillisecond);
// Height fields with the camera standing still: the ray march and shading alone, without the
// tiles generated as new ground comes into view.
void BM_Static(benchmark::State& s, const char* name) {
  renderLoop(s, makeMaterial(name, 1), static_cast<Rig>(s.range(0)), 1, false);
}
BENCHMARK_CAPTURE(BM_Static, soil, "soil")->ArgsProduct({{kDown, kMono}})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Static, sugar_beet, "sugar_beet")->ArgsProduct({{kMono}})->Unit(benchmark::kMillisecond);
// The downward height fields with every ray marched (RenderOptions::raster_ground off), to
// compare with BM_Flat and BM_Static above in the same run.
void BM_March(benchmark::State& s, const char* name) {
  renderLoop(s, makeMaterial(name, 1), kDown, 1, s.range(0) != 0, false);
}
BENCHMARK_CAPTURE(BM_March, soil, "soil")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_March, sugar_beet_weeds_uneven, "sugar_beet_weeds_uneven")->Arg(1)->Unit(benchmark::kMillisecond);
// The tilted camera's height fields with every ray marched one by one
// (RenderOptions::packet_march off), to compare with BM_Flat above in the same run.
void BM_OneByOne(benchmark::State& s, const char* name) {
  renderLoop(s, makeMaterial(name, 1), kMono, 1, true, true, false);
}
BENCHMARK_CAPTURE(BM_OneByOne, soil, "soil")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OneByOne, sand, "sand")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OneByOne, gravel, "gravel")->Unit(benchmark::kMillisecond);
}  // namespace
