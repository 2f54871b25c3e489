// Speed of the downward stereo odometer over preloaded 640x480 stereo pairs (issue 5: the
// default preset at least 1000 pairs per second on one core). The pairs are the first 60
// frames of the simulated field drive stereo-field-5m (0.5 m/s at 30 Hz, ~21 px per frame),
// rendered once before timing; the odometer runs through them in order and starts again
// (reset, not timed) at the end.
//
//   build/bin/bench_stereo_down                    # pairs_per_s is the figure to read
#include <benchmark/benchmark.h>

#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "agrivo/camera/stereo_rig.h"
#include "agrivo/odometry/stereo_down.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"

namespace {

using namespace agrivo;

struct Pairs {
  std::vector<std::vector<cv::Mat>> images;
  std::vector<TimeNs> stamps;
  StereoRig rig;
};

const Pairs& pairs() {
  static const Pairs p = [] {
    sim::Scenario sc = sim::namedScenario("stereo-field-5m");
    sc.max_frames = 60;
    sc.sensor.blur_samples = 1;  // rendering cost only: the odometer sees sharp frames
    const sim::SequenceSimulator s(sc);
    Pairs out;
    const auto cams = s.writtenCalibrations();
    out.rig = StereoRig{cams[0].camera, cams[1].camera, cams[0].T_BS, cams[1].T_BS};
    struct Sink : sim::FrameSink {
      Pairs* p;
      void consume(const sim::SimFrame& f) override {
        p->images.push_back(f.images);
        p->stamps.push_back(f.t_ns);
      }
    } sink;
    sink.p = &out;
    s.run(sink, 2);
    return out;
  }();
  return p;
}

ImageViewU8 view(const cv::Mat& m) {
  return ImageViewU8(m.ptr<std::uint8_t>(0), m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step[0]));
}

void runOdometer(benchmark::State& state, const StereoDownOptions& options) {
  const Pairs& p = pairs();
  cv::setNumThreads(1);  // one core: no OpenCV worker threads inside the odometer either
  StereoDownOdometer odo(p.rig, options);
  std::size_t k = 0;
  int lost = 0;
  for (auto _ : state) {
    if (k == p.images.size()) {
      state.PauseTiming();
      odo.reset();
      k = 0;
      state.ResumeTiming();
    }
    const StereoDownResult r =
        odo.process(view(p.images[k][0]), view(p.images[k][1]), p.stamps[k]);
    lost += r.status == TrackingStatus::kLost;
    benchmark::DoNotOptimize(r.pose_W_V);
    ++k;
  }
  state.counters["pairs_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["lost"] = lost;
}

void BM_StereoDownDefault(benchmark::State& state) {
  runOdometer(state, StereoDownOptions::defaultPreset());
}
void BM_StereoDownSeed(benchmark::State& state) { runOdometer(state, StereoDownOptions::seedPreset()); }
// The default preset without its direct refinement (the window fit alone): what the refinement
// costs, measured in the same run.
// The direct refinement started from the windows' fit on every frame (no fast path).
void BM_StereoDownWindowsEveryFrame(benchmark::State& state) {
  StereoDownOptions o = StereoDownOptions::defaultPreset();
  o.direct_fast_path = false;
  runOdometer(state, o);
}
void BM_StereoDownWindowsOnly(benchmark::State& state) {
  StereoDownOptions o = StereoDownOptions::defaultPreset();
  o.direct_refinement = false;
  runOdometer(state, o);
}

}  // namespace

BENCHMARK(BM_StereoDownDefault)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_StereoDownSeed)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_StereoDownWindowsEveryFrame)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_StereoDownWindowsOnly)->Unit(benchmark::kMillisecond)->MinTime(3.0);
