#pragma once
// Synthetic trajectories for the eval tests.
#include <cmath>

#include "agrivo/geometry/trajectory.h"

namespace agrivo::test {

/// A planar drive: forward at `speed` m/s while turning at `yaw_rate` rad/s, sampled at
/// `rate_hz` from t0_ns, `n` poses, with a small vertical wave so that 3D fits are defined.
inline Trajectory makeDrive(std::size_t n, double speed = 1.0, double yaw_rate = 0.05,
                            double rate_hz = 10.0, TimeNs t0_ns = 1'000'000'000) {
  Trajectory t;
  double x = 0, y = 0, yaw = 0;
  const double dt = 1.0 / rate_hz;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 0.2 * std::sin(0.1 * static_cast<double>(i));
    t.poses.push_back({t0_ns + static_cast<TimeNs>(std::llround(static_cast<double>(i) * dt * 1e9)),
                       SE3d::fromYaw(yaw, Eigen::Vector3d(x, y, z))});
    x += speed * dt * std::cos(yaw);
    y += speed * dt * std::sin(yaw);
    yaw += yaw_rate * dt;
  }
  return t;
}

}  // namespace agrivo::test
