// Speed of the downward stereo odometer over preloaded 640x480 stereo pairs (issue 5: the
// default preset at least 1000 pairs per second on one core). The pairs are the first 60
// frames of the simulated field drive stereo-field-5m (0.5 m/s at 30 Hz, ~21 px per frame),
// rendered once before timing; the odometer runs through them in order and starts again
// (reset, not timed) at the end.
//
//   build/bin/bench_stereo_down                    # pairs_per_s is the figure to read
// The counters ms_fast, ms_fast_keyframe, ms_windows give the mean time of each kind of frame
// (aligned on the fast path; the same and a new keyframe; windows matched), *_share their
// fraction of the frames; ms_frame0 and ms_frame1 the start-up, the first two frames of a
// pass (the first keyframe; the first step, without a motion prediction).
#include <benchmark/benchmark.h>

#include <memory>
#include <opencv2/core.hpp>
#include <string>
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
  // Where the time goes, from each result's time_ms: frames aligned on the fast path alone,
  // fast-path frames that also made a new keyframe, and the rest (windows matched: first
  // frames, fallbacks, the windows-every-frame variant).
  double ms[3] = {0, 0, 0};
  int count[3] = {0, 0, 0};
  double ms_start[2] = {0, 0};  // the first and second frame of each pass (start-up)
  int count_start[2] = {0, 0};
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
    const bool fast = r.direct_used && r.windows_used == 0;
    const int c = fast ? (r.keyframe ? 1 : 0) : 2;
    ms[c] += r.time_ms;
    ++count[c];
    if (k < 2) {
      ms_start[k] += r.time_ms;
      ++count_start[k];
    }
    benchmark::DoNotOptimize(r.pose_W_V);
    ++k;
  }
  state.counters["pairs_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["lost"] = lost;
  const char* names[3] = {"ms_fast", "ms_fast_keyframe", "ms_windows"};
  const double n = static_cast<double>(count[0] + count[1] + count[2]);
  for (int c = 0; c < 3; ++c) {
    state.counters[names[c]] = count[c] > 0 ? ms[c] / count[c] : 0.0;
    state.counters[std::string(names[c]) + "_share"] = n > 0 ? count[c] / n : 0.0;
  }
  for (int j = 0; j < 2; ++j)
    state.counters[j == 0 ? "ms_frame0" : "ms_frame1"] = count_start[j] > 0 ? ms_start[j] / count_start[j] : 0.0;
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
