// Evaluation of the mono ground odometer on the simulated seed-000 scenarios: renders each
// scenario in memory (the simulator's rig, noise and ground truth), runs the seed and the
// default preset side by side on the same frames and prints the acceptance table:
// end-point error as % of the path, heading error at the end, lost frames, time per frame.
// Usage, options and the table's columns: kUsage below (printed by --help).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "agrivo/geometry/angles.h"
#include "agrivo/io/mono_ground_config.h"
#include "agrivo/io/scenario_io.h"
#include "agrivo/odometry/mono_ground.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"
#include "eval_cli.h"

namespace {
using namespace agrivo;

struct Run {
  explicit Run(MonoGroundOdometer o) : odo(std::move(o)) {}
  MonoGroundOdometer odo;
  int lost = 0;
  int keyframes = 0;
  double ms = 0.0;
  double max_ms = 0.0;
  SE2d last;
  int frames = 0;
};

class Sink : public sim::FrameSink {
 public:
  std::vector<Run>* runs = nullptr;
  SE2d gt_last;
  double path_m = 0.0;
  double turn_rad = 0.0;
  bool verbose = false;
  void consume(const sim::SimFrame& f) override {
    const SE2d gt = SE2d::fromSE3(f.T_w_b);
    if (have_) {
      path_m += (gt.translation() - gt_last.translation()).norm();
      turn_rad += std::abs(normalizeAngle(gt.theta() - gt_last.theta()));
    }
    have_ = true;
    gt_last = gt;
    const cv::Mat& img = f.images[0];
    const ImageViewU8 view(img.data, img.cols, img.rows, static_cast<std::ptrdiff_t>(img.step));
    for (Run& r : *runs) {
      const MonoGroundResult res = r.odo.process(view, f.t_ns);
      if (res.status == TrackingStatus::kLost) ++r.lost;
      if (res.keyframe) ++r.keyframes;
      r.ms += res.time_ms;
      r.max_ms = std::max(r.max_ms, res.time_ms);
      r.last = res.pose_W_V;
      ++r.frames;
      if (verbose && &r == &runs->back())
        std::printf("  %4zu %-12s used %3d rej %3d kf %d est (%.4f %.4f %.3f) gt (%.4f %.4f %.3f) rp %.3f %.3f rms %.2f %s\n",
                    f.index, toString(res.status).c_str(), res.features_used, res.features_rejected,
                    res.keyframe ? 1 : 0, res.pose_W_V.x(), res.pose_W_V.y(),
                    rad2deg(res.pose_W_V.theta()), gt.x(), gt.y(), rad2deg(gt.theta()),
                    rad2deg(res.roll), rad2deg(res.pitch), res.rms_px, res.message.c_str());
    }
  }

 private:
  bool have_ = false;
};

/// Sink that stores the frames to a file (for --cache).
class CacheWriter : public sim::FrameSink {
 public:
  explicit CacheWriter(const std::string& path, sim::FrameSink* next) : out_(path, std::ios::binary), next_(next) {}
  bool ok() const { return static_cast<bool>(out_); }
  void consume(const sim::SimFrame& f) override {
    const cv::Mat& img = f.images[0];
    const std::uint64_t idx = f.index;
    const std::int64_t t = f.t_ns;
    const std::int32_t w = img.cols, h = img.rows;
    const Eigen::Matrix<double, 4, 4> T = f.T_w_b.matrix();
    out_.write(reinterpret_cast<const char*>(&idx), sizeof idx);
    out_.write(reinterpret_cast<const char*>(&t), sizeof t);
    out_.write(reinterpret_cast<const char*>(T.data()), sizeof(double) * 16);
    out_.write(reinterpret_cast<const char*>(&w), sizeof w);
    out_.write(reinterpret_cast<const char*>(&h), sizeof h);
    for (int r = 0; r < h; ++r) out_.write(reinterpret_cast<const char*>(img.ptr(r)), w);
    next_->consume(f);
  }

 private:
  std::ofstream out_;
  sim::FrameSink* next_;
};

/// Replays a cache file into a sink; false when there is none (throws on a damaged one).
bool replayCache(const std::string& path, sim::FrameSink* sink) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  sim::SimFrame f;
  while (true) {
    std::uint64_t idx = 0;
    std::int64_t t = 0;
    std::int32_t w = 0, h = 0;
    Eigen::Matrix<double, 4, 4> T;
    if (!in.read(reinterpret_cast<char*>(&idx), sizeof idx)) break;
    in.read(reinterpret_cast<char*>(&t), sizeof t);
    in.read(reinterpret_cast<char*>(T.data()), sizeof(double) * 16);
    in.read(reinterpret_cast<char*>(&w), sizeof w);
    in.read(reinterpret_cast<char*>(&h), sizeof h);
    if (!in || w <= 0 || h <= 0) throw std::runtime_error("damaged frame cache " + path);
    f.index = idx;
    f.t_ns = t;
    f.T_w_b = SE3d(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), Eigen::Vector3d(T.topRightCorner<3, 1>()));
    f.images.assign(1, cv::Mat(h, w, CV_8UC1));
    in.read(reinterpret_cast<char*>(f.images[0].data), static_cast<std::streamsize>(w) * h);
    if (!in) throw std::runtime_error("damaged frame cache " + path);
    sink->consume(f);
  }
  return true;
}

}  // namespace

const char* const kUsage =
    "Evaluation of the mono ground odometer on the simulated seed-000 scenarios: renders each\n"
    "scenario in memory (the simulator's rig, noise and ground truth), runs the seed and the\n"
    "default preset side by side on the same frames and prints the acceptance table:\n"
    "end-point error as % of the path, heading error at the end, lost frames, time per frame.\n"
    "\n"
    "  build/bin/eval_mono_ground                      # all seven acceptance scenarios\n"
    "  build/bin/eval_mono_ground mono-spin-180 --threads 2 --max-frames 200\n"
    "  build/bin/eval_mono_ground --default-only --config my_options.yaml --verbose\n"
    "  build/bin/eval_mono_ground mono-aisle-3m --cache /tmp/frames   # render once, then reuse\n"
    "  build/bin/eval_mono_ground mono-straight-concrete-1.52m --seed 7   # another texture/noise draw\n"
    "  build/bin/eval_mono_ground my_scenario.yaml       # a scenario file (docs/simulator.md)\n"
    "\n"
    "--seed N replaces the scenario's seed (texture, noise, path perturbations): the spread over\n"
    "seeds shows how much of a figure is chance.\n"
    "--cache DIR keeps each scenario's rendered frames in DIR/<scenario>[-s<seed>][-<max frames>].frames\n"
    "(raw 8-bit images with their stamps and true poses) and reads them back on later runs instead\n"
    "of rendering: for tuning only (a changed renderer needs a fresh cache).\n";

int main(int argc, char** argv) {
  std::vector<std::string> names;
  int threads = 1;
  int max_frames = 0;
  bool verbose = false;
  bool only_default = false;
  std::string config;
  std::string cache;
  long long seed = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--max-frames" && i + 1 < argc) max_frames = std::atoi(argv[++i]);
    else if (a == "--verbose") verbose = true;
    else if (a == "--config" && i + 1 < argc) config = argv[++i];
    else if (a == "--default-only") only_default = true;
    else if (a == "--cache" && i + 1 < argc) cache = argv[++i];
    else if (a == "--seed" && i + 1 < argc) seed = std::atoll(argv[++i]);
    else if (const auto rc = agrivo::bench::helpOrUnknownOption(a, argv[0], kUsage)) return *rc;
    else names.push_back(a);
  }
  if (names.empty())
    names = {"mono-straight-tape-3.05m",  "mono-straight-concrete-1.52m",
             "mono-straight-sand-1.52m",  "mono-straight-gravel-1.52m", "mono-aisle-3m",
             "mono-spin-180",             "mono-square-1.5m"};
  std::printf("%-30s %-8s %9s %9s %10s %8s %6s %5s %8s %8s\n", "scenario", "preset", "path_m",
              "end_mm", "end_%path", "head_deg", "lost", "kf", "ms/frame", "max_ms");
  for (const std::string& name : names) {
    sim::Scenario sc = loadScenario(name);  // a catalogue name or a scenario YAML file
    if (max_frames > 0) sc.max_frames = max_frames;
    if (seed >= 0) sc.seed = static_cast<decltype(sc.seed)>(seed);
    const sim::SequenceSimulator simu(sc);
    const auto cal = simu.writtenCalibrations().at(0);
    std::vector<Run> runs;
    if (!only_default)
      runs.emplace_back(MonoGroundOdometer(cal.camera, cal.T_BS, MonoGroundOptions::seedPreset()));
    runs.emplace_back(MonoGroundOdometer(
        cal.camera, cal.T_BS,
        config.empty() ? MonoGroundOptions::defaultPreset()
                       : readMonoGroundOptions(config, MonoGroundOptions::defaultPreset())));
    Sink sink;
    sink.runs = &runs;
    sink.verbose = verbose;
    if (cache.empty()) {
      simu.run(sink, threads);
    } else {
      const std::string file =
          cache + "/" + sc.name + (seed >= 0 ? "-s" + std::to_string(seed) : "") +
          (max_frames > 0 ? "-" + std::to_string(max_frames) : "") + ".frames";
      if (!replayCache(file, &sink)) {
        CacheWriter writer(file + ".tmp", &sink);
        if (!writer.ok()) {
          std::fprintf(stderr, "cannot write %s\n", file.c_str());
          return 1;
        }
        simu.run(writer, threads);
        std::rename((file + ".tmp").c_str(), file.c_str());
      }
    }
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const Run& r = runs[k];
      const double end = (r.last.translation() - sink.gt_last.translation()).norm();
      const double head = rad2deg(normalizeAngle(r.last.theta() - sink.gt_last.theta()));
      std::printf("%-30s %-8s %9.3f %9.2f %10.3f %8.3f %6d %5d %8.3f %8.3f\n", name.c_str(),
                  only_default || k == 1 ? "default" : "seed", sink.path_m, end * 1e3,
                  sink.path_m > 0 ? 100.0 * end / sink.path_m : 0.0, head, r.lost, r.keyframes,
                  r.ms / std::max(1, r.frames), r.max_ms);
    }
    std::fflush(stdout);
  }
  return 0;
}
