#pragma once
// Rigs and scenes shared by the renderer tests: the two seeds' cameras over analytic ground.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/analytic_material.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/renderer.h"

namespace agrivo::sim::test {

/// Seed 000's mono camera: 640x480, 0.9 m high, 0.2 m ahead of the turning centre, pitched
/// 20 deg down; f = 535 px puts the ground 1.5 m ahead of the turning centre at row 380.
inline Camera monoCamera() {
  Camera c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 535.0;
  c.cx = 319.5;
  c.cy = 239.5;
  return c;
}
inline SE3d monoMount() { return cameraMountPose(0.2, 0.0, 0.9, deg2rad(20.0)); }

/// Seed 001's downward camera: 640x480, 453 mm above the ground, f = 574 px.
inline Camera downCamera() {
  Camera c = monoCamera();
  c.fx = c.fy = 574.0;
  return c;
}
inline SE3d downMount(double y = 0.0) { return cameraMountPose(0.0, y, 0.453, kPi / 2); }

inline std::shared_ptr<Scene> analyticScene(std::uint64_t seed, double relief_m = 0.0) {
  AnalyticMaterialParams p = AnalyticMaterialParams::randomTexture(seed);
  if (relief_m > 0.0) {
    p.height_waves.push_back({{2 * kPi / 0.31, 2 * kPi / 0.57}, 0.5 * relief_m, 0.3});
    p.height_waves.push_back({{-2 * kPi / 0.23, 2 * kPi / 0.41}, 0.5 * relief_m, 1.1});
  }
  auto scene = std::make_shared<Scene>();
  scene->ground = std::make_shared<Terrain>(std::make_shared<AnalyticMaterial>(p));
  return scene;
}

/// A scene of one named material (material_library.h) with seed 1.
inline std::shared_ptr<Scene> materialScene(const std::string& name) {
  auto scene = std::make_shared<Scene>();
  scene->ground = std::make_shared<Terrain>(makeMaterial(name, 1));
  return scene;
}

// The renderer's sub-sample rays (camera frame, rounded to float) and per-pixel sub-sample
// angles, in its order (Renderer's constructor).
struct Rays {
  std::vector<Eigen::Vector3f> dirs;
  std::vector<float> angle;
};
inline Rays raysOf(const Camera& c, int ss) {
  Rays r;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          Eigen::Vector3d ray;
          if (c.unproject({u - 0.5 + (sx + 0.5) / ss, v - 0.5 + (sy + 0.5) / ss}, &ray))
            r.dirs.push_back(ray.cast<float>());
          else
            r.dirs.emplace_back(nan, nan, nan);
        }
      Eigen::Vector3d r0, r1;
      double ang = 1.0 / c.fx;
      if (c.unproject({u - 0.5, v + 0.0}, &r0) && c.unproject({u + 0.5, v + 0.0}, &r1))
        ang = std::acos(std::clamp(r0.dot(r1), -1.0, 1.0));
      r.angle.push_back(static_cast<float>(ang / ss));
    }
  return r;
}

}  // namespace agrivo::sim::test
