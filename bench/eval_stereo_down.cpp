// Evaluation of the downward stereo odometer (issue 5) on the simulated seed-001 sequences:
// renders each scenario once (SequenceSimulator::run, both cores) and feeds every frame to the
// seed preset and the default preset, then prints the acceptance table.
// Usage, options and the table's columns: kUsage below (printed by --help).

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "agrivo/camera/stereo_rig.h"
#include "agrivo/core/error.h"
#include "agrivo/geometry/se2.h"
#include "agrivo/io/stereo_down_config.h"
#include "agrivo/odometry/stereo_down.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"
#include "eval_cli.h"

namespace {

using namespace agrivo;

struct Run {
  std::string name;
  std::unique_ptr<StereoDownOdometer> odo;
  StereoDownResult last;
  int lost = 0, keyframes = 0, warnings = 0;
  double time_ms = 0.0, max_height_err = 0.0;
  int frames = 0;
};

class Sink : public sim::FrameSink {
 public:
  Sink(const sim::SequenceSimulator& s, std::vector<Run>* runs, bool verbose)
      : sim_(s), runs_(runs), verbose_(verbose) {}
  void consume(const sim::SimFrame& f) override {
    const cv::Mat& l = f.images[0];
    const ImageViewU8 lv(l.ptr<std::uint8_t>(0), l.cols, l.rows, static_cast<std::ptrdiff_t>(l.step[0]));
    ImageViewU8 rv;
    if (f.images.size() > 1) {
      const cv::Mat& r = f.images[1];
      rv = ImageViewU8(r.ptr<std::uint8_t>(0), r.cols, r.rows, static_cast<std::ptrdiff_t>(r.step[0]));
    }
    for (Run& run : *runs_) {
      run.last = run.odo->stereo() ? run.odo->process(lv, rv, f.t_ns) : run.odo->process(lv, f.t_ns);
      run.frames++;
      run.time_ms += run.last.time_ms;
      run.lost += run.last.status == TrackingStatus::kLost;
      run.keyframes += run.last.keyframe;
      run.warnings += run.last.near_speed_limit;
      if (verbose_) {
        const SE2d gt = SE2d::fromSE3(f.T_w_b);
        std::printf("  %-14s %3zu %-8s x %.5f y %.5f th %.4f | gt %.5f %.5f %.4f h %.4f w %d/%d kf %d direct %d %d/%d %s\n",
                    run.name.c_str(), f.index, toString(run.last.status).c_str(),
                    run.last.pose_W_V.x(), run.last.pose_W_V.y(), run.last.pose_W_V.theta(), gt.x(),
                    gt.y(), gt.theta(), run.last.height_m, run.last.windows_used,
                    run.last.windows_total, run.last.keyframe ? 1 : 0, run.last.direct_used ? 1 : 0,
                    run.last.direct_inliers, run.last.direct_points, run.last.message.c_str());
        if (verbose_ && run.name == "default")
          for (const auto& w : run.last.windows)
            std::printf("      win ref (%.0f %.0f) -> (%.2f %.2f) peak %.3f ratio %.2f d %.2f dy %.2f z %.4f %s\n",
                        w.uv_ref.x(), w.uv_ref.y(), w.uv.x(), w.uv.y(), w.peak, w.peak_ratio,
                        w.disparity_px, w.disparity_y_px, w.depth_m, w.used ? "used" : "-");
      }
    }
    last_gt_ = f.T_w_b;
    path_ += (f.T_w_b.translation() - prev_t_).head<2>().norm();
    prev_t_ = f.T_w_b.translation();
  }
  SE3d last_gt_;
  double path_ = 0.0;

 private:
  const sim::SequenceSimulator& sim_;
  std::vector<Run>* runs_;
  bool verbose_;
  Eigen::Vector3d prev_t_ = Eigen::Vector3d::Zero();
};

}  // namespace

const char* const kUsage =
    "Evaluation of the downward stereo odometer (issue 5) on the simulated seed-001 sequences:\n"
    "renders each scenario once (SequenceSimulator::run, both cores) and feeds every frame to the\n"
    "seed preset and the default preset, then prints the acceptance table.\n"
    "\n"
    "  build/bin/eval_stereo_down                       # all lathe tracks, dynamic, field\n"
    "  build/bin/eval_stereo_down lathe-soil-flat ...   # some scenarios\n"
    "  options: --threads N (render threads, default 2), --frames N (first N frames only),\n"
    "           --mono (also the mono-downward mode on the left camera), --verbose (per frame),\n"
    "           --default-only (not the seed preset),\n"
    "           --options FILE (YAML overriding the default preset's options),\n"
    "           --cache DIR (keep the rendered frames as PNG there and reuse them: development)\n"
    "\n"
    "Distance error: (|t_end| - |t_end_true|) / |t_end_true| of the planar end position (%);\n"
    "end-point error: |t_end - t_end_true| / path length (%); heading error at the end (deg).\n";

int main(int argc, char** argv) {
  std::vector<std::string> names;
  int threads = 2, frames = 0;
  bool mono = false, verbose = false, default_only = false;
  std::string cache, options_file;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--frames" && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (a == "--mono") mono = true;
    else if (a == "--verbose") verbose = true;
    else if (a == "--default-only") default_only = true;
    else if (a == "--cache" && i + 1 < argc) cache = argv[++i];
    else if (a == "--options" && i + 1 < argc) options_file = argv[++i];
    else if (const auto rc = agrivo::bench::helpOrUnknownOption(a, argv[0], kUsage)) return *rc;
    else names.push_back(a);
  }
  if (names.empty()) {
    for (const auto& info : sim::scenarioNames())
      if (info.name.rfind("lathe-", 0) == 0) names.push_back(info.name);
    names.push_back("stereo-dynamic-5hz");
    names.push_back("stereo-field-5m");
  }
  try {
    std::printf("%-30s %-14s %9s %9s %9s %9s %6s %5s %5s %8s\n", "scenario", "preset", "true_mm",
                "est_mm", "dist_err%", "endpt_%", "hdg_deg", "lost", "kf", "ms/frame");
    const StereoDownOptions def_opt = options_file.empty()
                                          ? StereoDownOptions::defaultPreset()
                                          : readStereoDownOptions(options_file, StereoDownOptions::defaultPreset());
    double sum_abs[3] = {0, 0, 0}, worst[3] = {0, 0, 0};
    int lathe_count = 0;
    for (const std::string& name : names) {
      sim::Scenario sc = sim::namedScenario(name);
      if (frames > 0) sc.max_frames = frames;
      const sim::SequenceSimulator simulator(sc);
      const auto cams = simulator.writtenCalibrations();
      StereoRig rig{cams[0].camera, cams[1].camera, cams[0].T_BS, cams[1].T_BS};
      std::vector<Run> runs;
      if (!default_only)
        runs.push_back({"seed", std::make_unique<StereoDownOdometer>(rig, StereoDownOptions::seedPreset()), {}, 0, 0, 0, 0, 0, 0});
      runs.push_back({"default", std::make_unique<StereoDownOdometer>(rig, def_opt), {}, 0, 0, 0, 0, 0, 0});
      if (mono)
        runs.push_back({"mono-default", std::make_unique<StereoDownOdometer>(cams[0].camera, cams[0].T_BS, def_opt), {}, 0, 0, 0, 0, 0, 0});
      Sink sink(simulator, &runs, verbose);
      const std::filesystem::path dir = cache.empty() ? std::filesystem::path() : std::filesystem::path(cache) / (name + "-" + std::to_string(frames));
      if (!cache.empty() && std::filesystem::exists(dir / "done")) {
        for (std::size_t k = 0; k < simulator.frameCount(); ++k) {
          if (simulator.isDropped(k)) continue;
          sim::SimFrame f;
          f.index = k;
          f.t_ns = simulator.frameStamp(k);
          f.T_w_b = simulator.pose(k);
          for (int c = 0; c < 2; ++c)
            f.images.push_back(cv::imread((dir / (std::to_string(k) + "_" + std::to_string(c) + ".png")).string(), cv::IMREAD_GRAYSCALE));
          sink.consume(f);
        }
      } else if (!cache.empty()) {
        struct Saver : sim::FrameSink {
          sim::FrameSink* next;
          std::filesystem::path d;
          void consume(const sim::SimFrame& f) override {
            for (std::size_t c = 0; c < f.images.size(); ++c)
              cv::imwrite((d / (std::to_string(f.index) + "_" + std::to_string(c) + ".png")).string(), f.images[c]);
            next->consume(f);
          }
        } saver;
        saver.next = &sink;
        saver.d = dir;
        std::filesystem::create_directories(dir);
        simulator.run(saver, threads);
        std::FILE* done = std::fopen((dir / "done").string().c_str(), "w");
        if (done) std::fclose(done);
      } else {
        simulator.run(sink, threads);
      }
      const SE2d gt = SE2d::fromSE3(sink.last_gt_);
      const bool lathe = name.rfind("lathe-", 0) == 0;
      lathe_count += lathe;
      for (std::size_t k = 0; k < runs.size(); ++k) {
        const Run& r = runs[k];
        const SE2d& est = r.last.pose_W_V;
        const double t_true = gt.translation().norm(), t_est = est.translation().norm();
        const double derr = 100.0 * (t_est - t_true) / t_true;
        const double eerr = 100.0 * (est.translation() - gt.translation()).norm() / sink.path_;
        double dth = est.theta() - gt.theta();
        dth = std::atan2(std::sin(dth), std::cos(dth)) * 180.0 / 3.14159265358979323846;
        std::printf("%-30s %-14s %9.2f %9.2f %9.4f %9.4f %6.3f %5d %5d %8.3f\n", name.c_str(),
                    r.name.c_str(), 1000 * t_true, 1000 * t_est, derr, eerr, dth, r.lost,
                    r.keyframes, r.time_ms / std::max(1, r.frames));
        const std::size_t pk = r.name == "seed" ? 0 : r.name == "default" ? 1 : 2;
        if (lathe) {
          sum_abs[pk] += std::abs(derr);
          worst[pk] = std::max(worst[pk], std::abs(derr));
        }
      }
      std::fflush(stdout);
    }
    if (lathe_count > 0) {
      const char* pn[3] = {"seed", "default", "mono-default"};
      for (std::size_t k = default_only ? 1u : 0u; k < (mono ? 3u : 2u); ++k)
        std::printf("lathe tracks (%d), %-12s: mean |distance error| %.4f %%, worst %.4f %%\n",
                    lathe_count, pn[k], sum_abs[k] / lathe_count, worst[k]);
    }
  } catch (const agrivo::Error& e) {
    std::fprintf(stderr, "eval_stereo_down: %s\n", e.what());
    return 1;
  }
  return 0;
}
