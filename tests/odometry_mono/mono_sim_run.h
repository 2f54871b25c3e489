#pragma once
// Runs mono ground odometers on a simulated scenario rendered in memory (the simulator's rig,
// noise and ground truth) and measures the end-point and heading errors against the truth.
#include <cmath>
#include <vector>

#include "agrivo/geometry/angles.h"
#include "agrivo/odometry/mono_ground.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"

namespace agrivo::test {

struct MonoRunFigures {
  double path_m = 0.0;        ///< true path length (m)
  double end_error_m = 0.0;   ///< |estimated - true| end position (m)
  double heading_error_rad = 0.0;  ///< estimated - true heading at the end (rad, wrapped)
  int frames = 0;             ///< frames fed
  int lost = 0;               ///< frames reported lost
  int skipped = 0;            ///< frames_skipped summed over the results
  double mean_ms = 0.0;       ///< mean time per frame (ms)
  double endPercent() const { return path_m > 0 ? 100.0 * end_error_m / path_m : 0.0; }
  double headingDeg() const { return rad2deg(heading_error_rad); }
};

/// Renders `scenario` (on `threads` threads) and feeds every delivered frame to one odometer
/// per options set; `keep(k)` may drop nominal frames k from what the odometers see.
template <typename Keep>
std::vector<MonoRunFigures> runMonoScenario(const sim::Scenario& scenario,
                                            const std::vector<MonoGroundOptions>& presets,
                                            int threads, Keep keep) {
  const sim::SequenceSimulator simu(scenario);
  const auto cal = simu.writtenCalibrations().at(0);
  std::vector<MonoGroundOdometer> odos;
  for (const auto& o : presets) odos.emplace_back(cal.camera, cal.T_BS, o);
  std::vector<MonoRunFigures> fig(presets.size());
  std::vector<SE2d> last(presets.size());
  struct Sink : sim::FrameSink {
    std::vector<MonoGroundOdometer>* odos;
    std::vector<MonoRunFigures>* fig;
    std::vector<SE2d>* last;
    Keep* keep;
    bool have = false;
    SE2d gt_last;
    double path = 0.0;
    void consume(const sim::SimFrame& f) override {
      const SE2d gt = SE2d::fromSE3(f.T_w_b);
      if (have) path += (gt.translation() - gt_last.translation()).norm();
      have = true;
      gt_last = gt;
      if (!(*keep)(f.index)) return;
      const cv::Mat& img = f.images[0];
      const ImageViewU8 view(img.data, img.cols, img.rows, static_cast<std::ptrdiff_t>(img.step));
      for (std::size_t i = 0; i < odos->size(); ++i) {
        const MonoGroundResult r = (*odos)[i].process(view, f.t_ns);
        MonoRunFigures& g = (*fig)[i];
        ++g.frames;
        g.lost += r.status == TrackingStatus::kLost ? 1 : 0;
        g.skipped += r.frames_skipped;
        g.mean_ms += r.time_ms;
        (*last)[i] = r.pose_W_V;
      }
    }
  } sink;
  sink.odos = &odos;
  sink.fig = &fig;
  sink.last = &last;
  sink.keep = &keep;
  simu.run(sink, threads);
  for (std::size_t i = 0; i < fig.size(); ++i) {
    fig[i].path_m = sink.path;
    fig[i].end_error_m = (last[i].translation() - sink.gt_last.translation()).norm();
    fig[i].heading_error_rad = normalizeAngle(last[i].theta() - sink.gt_last.theta());
    fig[i].mean_ms /= std::max(1, fig[i].frames);
  }
  return fig;
}

inline std::vector<MonoRunFigures> runMonoScenario(const sim::Scenario& scenario,
                                                   const std::vector<MonoGroundOptions>& presets,
                                                   int threads = 2) {
  return runMonoScenario(scenario, presets, threads, [](std::size_t) { return true; });
}

}  // namespace agrivo::test
