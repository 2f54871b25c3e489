#pragma once
// Rendering a scenario frame by frame.
//
//   SequenceSimulator sim(scenario);               // builds the scene and the path
//   std::vector<cv::Mat> imgs = sim.renderFrame(k);  // on demand, any frame, any order
//   sim.run(sink, 2);                              // whole sequence on 2 threads, in order
//
// Frame k (k = 0 .. frameCount() - 1) is at t_k = k / rate_hz after the start, stamped
// start_time_ns + t_k; the body is at T_w_b(t_k) of the scenario's path (the world is the body
// at frame 0, so the first ground-truth pose is the identity). Dropped frames keep their
// nominal instant in the ground truth but are not rendered by run() and not given to the sink.
// Sensor noise of (frame k, camera c) is seeded by subSeed(seed, kNoise, k * 16 + c), so the
// images do not depend on the order or the number of threads they are rendered with.

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/core/time.h"
#include "agrivo/geometry/se3.h"
#include "agrivo/geometry/trajectory.h"
#include "agrivo/sim/renderer.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/vehicle_path.h"

namespace agrivo::sim {

/// A camera as the written calibration describes it (calibration error applied). io turns it
/// into an agrivo::CameraCalibration (sensor.yaml).
struct WrittenCamera {
  std::string name;    ///< "cam0", "cam1"
  Camera camera;       ///< intrinsics and distortion written
  SE3d T_BS;           ///< camera pose in the body frame written (ground-referenced)
  double rate_hz = 0;  ///< frame rate (Hz)
};

/// One rendered frame.
struct SimFrame {
  std::size_t index = 0;        ///< nominal frame number (counts dropped frames too)
  TimeNs t_ns = 0;              ///< time stamp (ns)
  SE3d T_w_b;                   ///< true body pose at the stamp
  std::vector<cv::Mat> images;  ///< CV_8UC1, one per rig camera (cam0 first)
};

/// Receives the frames of SequenceSimulator::run(), in frame order, on the calling thread.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void consume(const SimFrame& frame) = 0;
};

struct RunSummary {
  std::size_t frames_rendered = 0;  ///< frames delivered to the sink
  std::size_t frames_dropped = 0;   ///< nominal frames skipped as dropped
  double render_seconds = 0.0;      ///< wall time of the whole run (s), sink included
  int threads = 1;                  ///< threads used
  /// Frames delivered per second of wall time.
  double framesPerSecond() const {
    return render_seconds > 0 ? frames_rendered / render_seconds : 0.0;
  }
};

class SequenceSimulator {
 public:
  /// Validates the scenario (InvalidArgument) and builds its scene and path. photo: the
  /// texture of a "photo" ground (8-bit gray or BGR).
  explicit SequenceSimulator(Scenario scenario, const cv::Mat& photo = {});

  const Scenario& scenario() const { return scenario_; }
  const Scene& scene() const { return *scene_; }
  const VehiclePath& path() const { return *path_; }
  std::size_t cameraCount() const { return renderers_.size(); }

  /// Nominal frames (dropped ones included), limited by scenario.max_frames.
  std::size_t frameCount() const { return frame_count_; }
  /// Time of frame k since the start (ns) and its stamp (start_time_ns + that).
  TimeNs frameTime(std::size_t k) const;
  TimeNs frameStamp(std::size_t k) const { return scenario_.start_time_ns + frameTime(k); }
  /// True for frames missing from the written sequence.
  bool isDropped(std::size_t k) const;
  std::size_t droppedCount() const;
  /// True body pose at frame k.
  SE3d pose(std::size_t k) const;
  /// Exposure scale of the sensor at a time since the start (exposure changes).
  double exposureScale(TimeNs t_ns) const;

  /// Images of every camera at frame k (with motion blur, exposure, noise; dropped or not).
  /// Thread-safe; uses the scenario's RenderOptions (threads per frame included).
  std::vector<cv::Mat> renderFrame(std::size_t k) const;
  /// Closed loop: images of every camera for the body at T_w_b at t_ns since the start (no
  /// motion blur; moving objects and exposure follow t_ns); noise seeded by noise_index
  /// (use a new index per call for independent noise).
  std::vector<cv::Mat> renderAt(const SE3d& T_w_b, TimeNs t_ns,
                                std::uint64_t noise_index = 0) const;

  /// Trims the tile caches of the terrain and the box textures (Terrain::beginEpoch). For
  /// on-demand callers (renderFrame, renderAt): call between frames, never while a frame is
  /// being rendered on another thread. run() does it itself.
  void trimCaches();

  /// T_w_b at every nominal frame instant, stamped (dropped frames included); first = identity.
  Trajectory groundTruth() const;
  /// The calibrations to write: the rig's cameras with the calibration error applied.
  std::vector<WrittenCamera> writtenCalibrations() const;

  /// Renders every frame that is not dropped on `threads` threads (whole frames per thread)
  /// and hands them to the sink in frame order. Between batches of frames the terrain's tile
  /// cache is trimmed (Terrain::beginEpoch). Exceptions of the sink or the renderer propagate
  /// (frames already delivered stay delivered).
  RunSummary run(FrameSink& sink, int threads = 1) const;

 private:
  std::vector<cv::Mat> render(std::size_t k, const std::vector<const Renderer*>& renderers) const;
  void trimCachesNow() const;
  std::vector<cv::Mat> finish(const std::vector<cv::Mat>& radiance, TimeNs t_ns,
                              std::uint64_t noise_index) const;

  Scenario scenario_;
  std::shared_ptr<Scene> scene_;
  std::unique_ptr<VehiclePath> path_;
  std::vector<std::unique_ptr<Renderer>> renderers_;        ///< scenario's RenderOptions
  std::vector<std::unique_ptr<Renderer>> batch_renderers_;  ///< threads = 1
  std::size_t frame_count_ = 0;
  std::vector<bool> dropped_;
};

}  // namespace agrivo::sim
