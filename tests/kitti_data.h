#pragma once
// KITTI frames that the real-data tests share (../shared/data/kitti, SOURCE.txt in each folder;
// read in place, never copied): the sequence-06 frame pairs with their ground-truth motion,
// and the helpers to read them. Used by tests/calib/test_calib_kitti.cpp and
// tests/odometry_mono/test_mono_kitti.cpp.
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/core/image_view.h"
#include "agrivo/geometry/se3.h"
#include "agrivo/io/trajectory_io.h"
#include "test_paths.h"

namespace agrivo::test::kitti {

/// Two frames and the ground-truth motion between them.
struct Pair {
  std::string name;
  cv::Mat a, b;
  SE3d T_c0_c1;  ///< the camera at b in the camera at a
};

inline ImageViewU8 view(const cv::Mat& m) {
  return ImageViewU8(m.data, m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step));
}

/// Camera poses (cam0-to-world) of a KITTI pose file, line k = frame k.
inline std::vector<SE3d> readPoses(const std::filesystem::path& file) {
  std::vector<SE3d> out;
  for (const StampedPose& p : readTrajectory(file).trajectory.poses) out.push_back(p.T_w_b);
  return out;
}

/// KITTI 04-12: fx = fy = 707.0912, cx = 601.8873, cy = 183.1104 (SOURCE.txt), rectified.
inline Camera camera06() { return Camera::pinhole(1226, 370, 707.0912, 707.0912, 601.8873, 183.1104); }

/// The sequence-06 pairs: 12->13 and 435->436 (cam0), 13->14 (the colour camera cam2, read as
/// gray). Empty when the data or any frame is missing.
inline std::vector<Pair> seq06Pairs() {
  const std::filesystem::path dir = sharedData() / "kitti/06-frame-pairs";
  if (!std::filesystem::exists(dir)) return {};
  const std::vector<SE3d> poses = readPoses(dir / "poses_06.txt");
  if (poses.size() < 437) return {};
  auto gray = [&](const char* f) { return cv::imread((dir / "image_0" / f).string(), cv::IMREAD_GRAYSCALE); };
  auto colour = [&](const char* f) { return cv::imread((dir / "image_2" / f).string(), cv::IMREAD_GRAYSCALE); };
  auto rel = [&](int i, int j) {
    return poses[static_cast<std::size_t>(i)].inverse() * poses[static_cast<std::size_t>(j)];
  };
  std::vector<Pair> pairs;
  pairs.push_back({"06: 12->13", gray("kitti06-12.png"), gray("kitti06-13.png"), rel(12, 13)});
  pairs.push_back({"06: 435->436", gray("kitti06-435.png"), gray("kitti06-436.png"), rel(435, 436)});
  // cam2 sits 6.6 cm beside cam0 with the same orientation and intrinsics (rectified): its
  // motion is cam0's conjugated by that offset.
  const SE3d T_c0_c2(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.0663, 0.0, 0.0));
  pairs.push_back({"06: 13->14 (colour cam)", colour("kitti06-13-color.png"), colour("kitti06-14-color.png"),
                   T_c0_c2.inverse() * rel(13, 14) * T_c0_c2});
  for (const Pair& p : pairs)
    if (p.a.empty() || p.b.empty()) return {};
  return pairs;
}

}  // namespace agrivo::test::kitti
