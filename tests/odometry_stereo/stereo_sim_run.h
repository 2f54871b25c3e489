#pragma once
// Runs simulated scenarios through StereoDownOdometer (rendered in memory, both cores) and
// compares with the simulator's ground truth.
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "agrivo/camera/stereo_rig.h"
#include "agrivo/geometry/se2.h"
#include "agrivo/odometry/stereo_down.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"

namespace agrivo::test {

inline ImageViewU8 view(const cv::Mat& m) {
  return ImageViewU8(m.ptr<std::uint8_t>(0), m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step[0]));
}

/// What one odometer made of a sequence.
struct StereoRun {
  std::vector<StereoDownResult> results;
  std::vector<SE2d> truth;  ///< planar ground truth at each processed frame
  double path_m = 0.0;      ///< true path length over the processed frames
  const StereoDownResult& last() const { return results.back(); }
  SE2d lastTruth() const { return truth.back(); }
  /// (|t_est| - |t_true|) / |t_true| at the end (-).
  double distanceError() const {
    return (last().pose_W_V.translation().norm() - lastTruth().translation().norm()) /
           lastTruth().translation().norm();
  }
  /// |t_est - t_true| / path length at the end (-).
  double endPointError() const {
    return (last().pose_W_V.translation() - lastTruth().translation()).norm() / path_m;
  }
  double headingError() const {  ///< rad, wrapped
    const double d = last().pose_W_V.theta() - lastTruth().theta();
    return std::atan2(std::sin(d), std::cos(d));
  }
  int lost() const {
    int n = 0;
    for (const auto& r : results) n += r.status == TrackingStatus::kLost;
    return n;
  }
};

/// The written calibration of a scenario as a StereoRig.
inline StereoRig rigOf(const sim::SequenceSimulator& s) {
  const auto c = s.writtenCalibrations();
  return StereoRig{c[0].camera, c[1].camera, c[0].T_BS, c[1].T_BS};
}

/// Feeds every rendered frame to each odometer (stereo ones get both images, mono ones the
/// left). `tamper` may change a frame's images before they are fed (e.g. blank them).
class MultiRunner : public sim::FrameSink {
 public:
  std::vector<StereoDownOdometer*> odometers;
  std::vector<StereoRun> runs;
  std::function<void(std::size_t, std::vector<cv::Mat>&)> tamper;
  void consume(const sim::SimFrame& f) override {
    std::vector<cv::Mat> imgs = f.images;
    if (tamper) tamper(f.index, imgs);
    runs.resize(odometers.size());
    for (std::size_t k = 0; k < odometers.size(); ++k) {
      StereoDownOdometer& o = *odometers[k];
      runs[k].results.push_back(o.stereo() ? o.process(view(imgs[0]), view(imgs[1]), f.t_ns)
                                           : o.process(view(imgs[0]), f.t_ns));
      const SE2d gt = SE2d::fromSE3(f.T_w_b);
      if (!runs[k].truth.empty()) runs[k].path_m += (gt.translation() - runs[k].truth.back().translation()).norm();
      runs[k].truth.push_back(gt);
      if (std::getenv("AGRIVO_TEST_VERBOSE")) {
        const StereoDownResult& r = runs[k].results.back();
        std::printf("odo %zu frame %zu %s x %.5f y %.5f th %.5f | gt %.5f %.5f %.5f used %d/%d kf %d skip %d r %.0f %s\n", k,
                    f.index, toString(r.status).c_str(), r.pose_W_V.x(), r.pose_W_V.y(),
                    r.pose_W_V.theta(), gt.x(), gt.y(), gt.theta(), r.windows_used, r.windows_total,
                    r.keyframe ? 1 : 0, r.frames_skipped, r.search_radius_px, r.message.c_str());
        if (std::getenv("AGRIVO_TEST_VERBOSE")[0] == '2')
          for (const auto& w : r.windows)
            std::printf("      win (%.0f %.0f) -> (%.2f %.2f) peak %.3f ratio %.2f d %.2f dy %.2f z %.4f %s\n",
                        w.uv_ref.x(), w.uv_ref.y(), w.uv.x(), w.uv.y(), w.peak, w.peak_ratio,
                        w.disparity_px, w.disparity_y_px, w.depth_m, w.used ? "used" : "-");
      }
    }
  }
};

}  // namespace agrivo::test
