// fillTile throughput per material (texels per second), at a fine and a coarse texel.
// Run: build/bin/bench_material --benchmark_repetitions=3

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "agrivo/sim/material_library.h"

namespace {

using agrivo::sim::MaterialPtr;

void fillTiles(benchmark::State& state, const MaterialPtr& m, double texel_m) {
  const int n = 256;
  std::vector<float> albedo(static_cast<std::size_t>(n) * n), height(albedo.size());
  double x0 = 0.0;
  for (auto _ : state) {
    m->fillTile({x0, 0.37, texel_m, n}, albedo.data(), height.data());
    benchmark::DoNotOptimize(albedo.data());
    x0 += n * texel_m;  // a new tile each time (no caching helps)
  }
  state.SetItemsProcessed(state.iterations() * n * n);
  state.counters["texel_mm"] = texel_m * 1e3;
}

void registerAll() {
  for (const std::string& name : agrivo::sim::materialNames()) {
    const MaterialPtr m = agrivo::sim::makeMaterial(name, 1);
    for (const double t : {1e-3, 8e-3}) {
      benchmark::RegisterBenchmark(
          ("fillTile/" + name + "/t=" + std::to_string(t * 1e3).substr(0, 3) + "mm").c_str(),
          [m, t](benchmark::State& s) { fillTiles(s, m, t); })
          ->Unit(benchmark::kMillisecond);
    }
  }
  const MaterialPtr uneven = agrivo::sim::makeMaterial("sugar_beet_weeds_uneven", 1);
  benchmark::RegisterBenchmark("fillTile/sugar_beet_weeds_uneven/t=1mm", [uneven](
                                                                             benchmark::State& s) {
    fillTiles(s, uneven, 1e-3);
  })->Unit(benchmark::kMillisecond);
  // The photo material on a synthetic 512 x 512 noise picture (the library reads no files).
  cv::Mat photo(512, 512, CV_8UC1);
  cv::randu(photo, 0, 255);
  const MaterialPtr ph = agrivo::sim::makePhotoMaterial(photo, 5e-4, 1);
  for (const double t : {1e-3, 8e-3}) {
    benchmark::RegisterBenchmark(
        ("fillTile/photo/t=" + std::to_string(t * 1e3).substr(0, 3) + "mm").c_str(),
        [ph, t](benchmark::State& s) { fillTiles(s, ph, t); })
        ->Unit(benchmark::kMillisecond);
  }
}

const int kRegistered = (registerAll(), 0);

}  // namespace
