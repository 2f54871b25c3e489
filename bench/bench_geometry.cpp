#include <benchmark/benchmark.h>

#include "agrivo/geometry/se2.h"
#include "agrivo/geometry/se3.h"

namespace {
void BM_SE3Compose(benchmark::State& state) {
  agrivo::SE3d a = agrivo::SE3d::fromRollPitchYaw(0.1, 0.2, 0.3, {1, 2, 3});
  const agrivo::SE3d b = agrivo::SE3d::fromRollPitchYaw(-0.01, 0.02, 0.03, {0.1, 0, 0});
  for (auto _ : state) {
    a = a * b;
    benchmark::DoNotOptimize(a);
  }
}
BENCHMARK(BM_SE3Compose);

void BM_SE3ExpLog(benchmark::State& state) {
  agrivo::SE3d::Vector6d xi;
  xi << 0.1, 0.2, 0.3, 0.01, -0.02, 0.5;
  for (auto _ : state) {
    const agrivo::SE3d T = agrivo::SE3d::exp(xi);
    benchmark::DoNotOptimize(xi = T.log());
  }
}
BENCHMARK(BM_SE3ExpLog);

void BM_SE2Compose(benchmark::State& state) {
  agrivo::SE2d a(1, 2, 0.3);
  const agrivo::SE2d b(0.01, 0.0, 0.001);
  for (auto _ : state) {
    a = a * b;
    benchmark::DoNotOptimize(a);
  }
}
BENCHMARK(BM_SE2Compose);
}  // namespace
