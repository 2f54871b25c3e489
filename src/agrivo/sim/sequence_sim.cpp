// Rendering a scenario: frame instants, drops, motion blur, sensor, parallel batches.

#include "agrivo/sim/sequence_sim.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <thread>

#include "agrivo/core/error.h"
#include "agrivo/geometry/angles.h"

namespace agrivo::sim {

SequenceSimulator::SequenceSimulator(Scenario scenario, const cv::Mat& photo)
    : scenario_(std::move(scenario)) {
  scenario_.validate();
  scene_ = buildScene(scenario_, photo);
  Perturbations p = scenario_.perturbations;
  p.seed = subSeed(scenario_.seed, SeedUse::kPath);
  path_ = std::make_unique<VehiclePath>(scenario_.path, p);
  RenderOptions batch = scenario_.render;
  batch.threads = 1;
  for (const RigCamera& c : scenario_.rig.cameras) {
    renderers_.push_back(std::make_unique<Renderer>(scene_, c.camera, c.T_BS, scenario_.render));
    batch_renderers_.push_back(std::make_unique<Renderer>(scene_, c.camera, c.T_BS, batch));
  }
  const double rate = scenario_.sensor.rate_hz;
  const double n = std::floor(static_cast<double>(path_->duration()) * rate / 1e9 + 1e-6);
  if (n > 1e8) throw InvalidArgument("scenario: more than 1e8 frames");
  // (validate() keeps start_time_ns >= 0; a second to spare for the stamps' rounding)
  if (path_->duration() > std::numeric_limits<TimeNs>::max() - scenario_.start_time_ns - 1'000'000'000)
    throw InvalidArgument("scenario: start_time_ns " + std::to_string(scenario_.start_time_ns) +
                          " plus the path's duration overflows the int64 ns time stamps");
  frame_count_ = static_cast<std::size_t>(n) + 1;
  if (scenario_.max_frames > 0)
    frame_count_ = std::min(frame_count_, static_cast<std::size_t>(scenario_.max_frames));
  dropped_.assign(frame_count_, false);
  for (int k : scenario_.sensor.dropped_frames)
    if (static_cast<std::size_t>(k) < frame_count_) dropped_[static_cast<std::size_t>(k)] = true;
  if (scenario_.sensor.drop_probability > 0.0)
    for (std::size_t k = 1; k < frame_count_; ++k) {  // frame 0 (the world frame) is kept
      const std::uint64_t h = subSeed(scenario_.seed, SeedUse::kDrops, k);
      const double u = static_cast<double>(h >> 11) * 0x1.0p-53;
      if (u < scenario_.sensor.drop_probability) dropped_[k] = true;
    }
}

TimeNs SequenceSimulator::frameTime(std::size_t k) const {
  return static_cast<TimeNs>(std::llround(static_cast<double>(k) * 1e9 / scenario_.sensor.rate_hz));
}

bool SequenceSimulator::isDropped(std::size_t k) const {
  return k < dropped_.size() && dropped_[k];
}

std::size_t SequenceSimulator::droppedCount() const {
  return static_cast<std::size_t>(std::count(dropped_.begin(), dropped_.end(), true));
}

SE3d SequenceSimulator::pose(std::size_t k) const { return path_->pose(frameTime(k)); }

double SequenceSimulator::exposureScale(TimeNs t_ns) const {
  const SensorSpec& s = scenario_.sensor;
  if (s.exposure_amplitude == 0.0) return 1.0;
  return 1.0 + s.exposure_amplitude * std::sin(2.0 * kPi * nsToSeconds(t_ns) / s.exposure_period_s);
}

std::vector<cv::Mat> SequenceSimulator::finish(const std::vector<cv::Mat>& radiance, TimeNs t_ns,
                                               std::uint64_t noise_index) const {
  std::vector<cv::Mat> out;
  const double scale = exposureScale(t_ns);
  for (std::size_t c = 0; c < radiance.size(); ++c)
    out.push_back(applySensor(radiance[c], scenario_.sensor.sensor, scale,
                              subSeed(scenario_.seed, SeedUse::kNoise, noise_index * 16 + c)));
  return out;
}

std::vector<cv::Mat> SequenceSimulator::render(
    std::size_t k, const std::vector<const Renderer*>& renderers) const {
  if (k >= frame_count_)
    throw InvalidArgument("frame " + std::to_string(k) + " out of range (" +
                          std::to_string(frame_count_) + " frames)");
  const TimeNs t = frameTime(k);
  const SensorSpec& s = scenario_.sensor;
  std::vector<cv::Mat> radiance;
  if (s.shutter_s > 0.0 && s.blur_samples > 1) {
    std::vector<SE3d> poses;
    std::vector<TimeNs> times;
    const double shutter_ns = s.shutter_s * 1e9;
    for (int i = 0; i < s.blur_samples; ++i) {
      const double off = shutter_ns * ((i + 0.5) / s.blur_samples - 0.5);
      const TimeNs ti = t + static_cast<TimeNs>(std::llround(off));
      times.push_back(ti);
      poses.push_back(path_->pose(ti));
    }
    for (const Renderer* r : renderers) radiance.push_back(r->renderRadianceBlurred(poses, times));
  } else {
    const SE3d T_w_b = path_->pose(t);
    for (const Renderer* r : renderers) radiance.push_back(r->renderRadiance(T_w_b, t));
  }
  return finish(radiance, t, k);
}

std::vector<cv::Mat> SequenceSimulator::renderFrame(std::size_t k) const {
  std::vector<const Renderer*> r;
  for (const auto& p : renderers_) r.push_back(p.get());
  return render(k, r);
}

std::vector<cv::Mat> SequenceSimulator::renderAt(const SE3d& T_w_b, TimeNs t_ns,
                                                 std::uint64_t noise_index) const {
  std::vector<cv::Mat> radiance;
  for (const auto& r : renderers_) radiance.push_back(r->renderRadiance(T_w_b, t_ns));
  // Closed-loop noise indices live apart from the frame indices (top bit set).
  return finish(radiance, t_ns, noise_index | (1ull << 59));
}

Trajectory SequenceSimulator::groundTruth() const {
  Trajectory t;
  t.poses.reserve(frame_count_);
  for (std::size_t k = 0; k < frame_count_; ++k) t.poses.push_back({frameStamp(k), pose(k)});
  return t;
}

std::vector<WrittenCamera> SequenceSimulator::writtenCalibrations() const {
  const CalibrationError& e = scenario_.calibration_error;
  const auto& cams = scenario_.rig.cameras;
  Eigen::Vector3d mid = Eigen::Vector3d::Zero();
  for (const RigCamera& c : cams) mid += c.T_BS.translation();
  mid /= static_cast<double>(cams.size());
  const Eigen::Matrix3d R_err =
      SE3d::fromRollPitchYaw(e.roll_rad, e.pitch_rad, e.yaw_rad).rotation();
  std::vector<WrittenCamera> out;
  for (const RigCamera& c : cams) {
    WrittenCamera w;
    w.name = c.name;
    w.rate_hz = scenario_.sensor.rate_hz;
    w.camera = c.camera;
    w.camera.fx *= 1.0 + e.focal_rel;
    w.camera.fy *= 1.0 + e.focal_rel;
    w.camera.cx += e.cx_px;
    w.camera.cy += e.cy_px;
    Eigen::Vector3d p = mid + (1.0 + e.baseline_rel) * (c.T_BS.translation() - mid);
    p.z() += e.height_m;
    w.T_BS = SE3d(Eigen::Matrix3d(R_err * c.T_BS.rotation()), p);
    out.push_back(w);
  }
  return out;
}

void SequenceSimulator::trimCaches() { trimCachesNow(); }

void SequenceSimulator::trimCachesNow() const {
  scene_->ground->beginEpoch();
  std::vector<const Terrain*> done;
  for (const BoxObject& box : scene_->boxes)
    if (box.texture && std::find(done.begin(), done.end(), box.texture.get()) == done.end()) {
      box.texture->beginEpoch();
      done.push_back(box.texture.get());
    }
}

RunSummary SequenceSimulator::run(FrameSink& sink, int threads) const {
  if (threads < 1) throw InvalidArgument("threads must be >= 1, got " + std::to_string(threads));
  const auto t0 = std::chrono::steady_clock::now();
  RunSummary summary;
  summary.threads = threads;
  summary.frames_dropped = droppedCount();
  std::vector<std::size_t> todo;
  for (std::size_t k = 0; k < frame_count_; ++k)
    if (!dropped_[k]) todo.push_back(k);
  std::vector<const Renderer*> renderers;
  for (const auto& p : batch_renderers_) renderers.push_back(p.get());

  const std::size_t batch = static_cast<std::size_t>(threads) * 2;
  for (std::size_t b0 = 0; b0 < todo.size(); b0 += batch) {
    const std::size_t b1 = std::min(todo.size(), b0 + batch);
    std::vector<std::vector<cv::Mat>> images(b1 - b0);
    std::vector<std::exception_ptr> errors(b1 - b0);
    std::atomic<std::size_t> next{b0};
    auto work = [&]() {
      for (std::size_t i = next++; i < b1; i = next++) {
        try {
          images[i - b0] = render(todo[i], renderers);
        } catch (...) {
          errors[i - b0] = std::current_exception();
        }
      }
    };
    const int n_threads =
        static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(threads), b1 - b0));
    std::vector<std::thread> pool;
    for (int i = 1; i < n_threads; ++i) pool.emplace_back(work);
    work();
    for (auto& th : pool) th.join();
    trimCachesNow();  // no frame is being rendered now
    for (std::size_t i = b0; i < b1; ++i) {
      if (errors[i - b0]) std::rethrow_exception(errors[i - b0]);
      SimFrame f;
      f.index = todo[i];
      f.t_ns = frameStamp(todo[i]);
      f.T_w_b = pose(todo[i]);
      f.images = std::move(images[i - b0]);
      sink.consume(f);
      ++summary.frames_rendered;
    }
  }
  summary.render_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace agrivo::sim
