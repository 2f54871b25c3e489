// Speed of the mono ground odometer over preloaded 640x480 frames (issue: the default preset at
// least 3000 frames per second on one core). The frames are the first 150 of the simulated
// mono-straight-{tape,concrete}-1.52m drives (concrete: the bird's-eye path) (10 Hz, 0.11 m/s), rendered once before timing; each
// iteration processes the next frame in order, and at the end of the frames the odometer is
// reset and starts again (the re-initialisation is part of the timing). Keyframe detection is
// included as it happens in a real drive. AGRIVO_MONO_OPTIONS=file.yaml overrides the default
// preset's options.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "agrivo/io/mono_ground_config.h"
#include "agrivo/odometry/mono_ground.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"

namespace {
using namespace agrivo;

struct Frames {
  Camera camera;
  SE3d T_BS;
  std::vector<cv::Mat> images;
  std::vector<TimeNs> stamps;
};

const Frames& frames(const std::string& scenario) {
  static std::map<std::string, Frames> cache;
  auto it = cache.find(scenario);
  if (it != cache.end()) return it->second;
  sim::Scenario sc = sim::namedScenario(scenario);
  sc.max_frames = 150;
  const sim::SequenceSimulator simu(sc);
  Frames f;
  const auto cal = simu.writtenCalibrations().at(0);
  f.camera = cal.camera;
  f.T_BS = cal.T_BS;
  for (std::size_t k = 0; k < simu.frameCount(); ++k) {
    if (simu.isDropped(k)) continue;
    f.images.push_back(simu.renderFrame(k).at(0));
    f.stamps.push_back(simu.frameStamp(k));
  }
  return cache.emplace(scenario, std::move(f)).first->second;
}

void runOdometer(benchmark::State& state, const std::string& scenario, bool seed) {
  const Frames& f = frames(scenario);
  MonoGroundOptions opt = seed ? MonoGroundOptions::seedPreset() : MonoGroundOptions::defaultPreset();
  // AGRIVO_MONO_OPTIONS=file.yaml overrides the default preset's options (sweeps).
  if (const char* file = std::getenv("AGRIVO_MONO_OPTIONS"); file && !seed)
    opt = readMonoGroundOptions(file, opt);
  MonoGroundOdometer odo(f.camera, f.T_BS, opt);
  std::size_t k = 0;
  std::int64_t lost = 0;
  std::string first_lost;
  int passes = 0;
  for (auto _ : state) {
    if (k == f.images.size()) {
      odo.reset();
      k = 0;
      ++passes;
    }
    const cv::Mat& img = f.images[k];
    const ImageViewU8 view(img.data, img.cols, img.rows, static_cast<std::ptrdiff_t>(img.step));
    const MonoGroundResult r = odo.process(view, f.stamps[k]);
    lost += r.status == TrackingStatus::kLost ? 1 : 0;
    if (r.status == TrackingStatus::kLost && first_lost.empty()) first_lost = "first loss: pass " + std::to_string(passes) + " frame " + std::to_string(k) + ": " + r.message;
    benchmark::DoNotOptimize(r.pose_W_V);
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
  state.counters["lost"] = static_cast<double>(lost);
  state.SetLabel(first_lost);
}

void BM_MonoDefault(benchmark::State& s, const char* sc) { runOdometer(s, sc, false); }
void BM_MonoSeed(benchmark::State& s, const char* sc) { runOdometer(s, sc, true); }

BENCHMARK_CAPTURE(BM_MonoDefault, tape, "mono-straight-tape-1.52m")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_MonoDefault, concrete, "mono-straight-concrete-1.52m")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_MonoSeed, tape, "mono-straight-tape-1.52m")->Unit(benchmark::kMicrosecond);

}  // namespace
