// What the ground raster (GroundRaster) does with one material's frames, as the renderer builds
// it: the levels it draws (their vertex grids, the sub-samples asking for each, the rows drawn
// over), how the first frame's sub-samples fare (a cell and the raster's crossing, a cell but
// left to the march, no cell: marched, or not descending), and how far the raster's frames lie
// from the march's (RenderOptions::raster_ground off) over a few moving frames. A program, not a
// benchmark: it makes the figures in docs/simulator_speed_log.md reproducible.
//
//   build/bin/raster_stats MATERIAL [FRAMES=5] [tilted|down]
//
// Seed 000's tilted mono rig (the default) or seed 001's downward camera, 640x480 at 2x2,
// moving 11 mm (tilted) or 10 mm (down) a frame along x, as render_frames.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/ground_raster.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/renderer.h"

int main(int argc, char** argv) {
  using namespace agrivo;
  using namespace agrivo::sim;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::printf("usage: raster_stats MATERIAL [FRAMES=5] [tilted|down]\n"
                "  the raster's levels and sub-samples in the first frame, and the pixels of FRAMES\n"
                "  moving frames that differ from the march's\n");
    return argc < 2 ? 2 : 0;
  }
  try {
    const std::string material = argv[1];
    const int frames = argc > 2 ? std::atoi(argv[2]) : 5;
    const bool down = argc > 3 && std::string(argv[3]) == "down";
    if (frames < 1) throw std::invalid_argument("FRAMES must be >= 1");
    auto scene = std::make_shared<Scene>();
    scene->ground = std::make_shared<Terrain>(makeMaterial(material, 1));
    RenderOptions raster_on, march;
    raster_on.threads = march.threads = 1;
    march.raster_ground = false;
    const double f = down ? 574.0 : 535.0;
    const Camera cam = Camera::pinhole(640, 480, f, f, 319.5, 239.5);
    const SE3d T_BS = down ? cameraMountPose(0, 0, 0.453, kPi / 2) : cameraMountPose(0.2, 0, 0.9, deg2rad(20));
    const Renderer with(scene, cam, T_BS, raster_on), without(scene, cam, T_BS, march);
    const double step = down ? 0.01 : 0.011;
    const int ss = raster_on.supersampling, nss = ss * ss;

    // The first frame's raster, as renderRadiance builds it.
    const SE3d T_ws = T_BS;  // (the body at the origin)
    GroundRaster raster(raster_on.raster);
    const auto& rays = with.subSampleRays();
    const auto& angles = with.subSampleAngles();
    raster.build(*scene->ground, cam, T_ws.rotation(), T_ws.translation(), rays.data(), angles.data(), ss,
                 scene->max_range_m, raster_on.relief_footprint_scale);
    std::printf("%s %s: camera %.3f m above the relief's top (%.3f m deep): %s\n", material.c_str(),
                down ? "down" : "tilted", T_ws.translation().z() - scene->ground->maxHeight(),
                scene->ground->maxHeight() - scene->ground->minHeight(),
                scene->ground->oneLevelPerRay(T_ws.translation().z()) ? "one level per ray"
                                                                     : "the level goes coarser along a ray");
    std::printf("level  vertices        sub-samples asking  rows drawn\n");
    for (std::size_t i = 0; i < raster.levelsDrawn(); ++i) {
      const GroundRaster::LevelDrawn l = raster.levelDrawn(i);
      std::printf("%5d  %5d x %-5d  %9.0f           %4d .. %d\n", l.level, l.vertices_x, l.vertices_y, l.samples,
                  l.y_first, l.y_end - 1);
    }
    long hits = 0, left = 0, no_cell = 0, not_descending = 0;
    const Eigen::Matrix3d R = T_ws.rotation();
    for (std::size_t k = 0; k < rays.size(); ++k) {
      const Eigen::Vector3d d = R * rays[k].cast<double>();
      if (std::isnan(rays[k].z()) || !(d.z() < -1e-12)) {
        ++not_descending;
        continue;
      }
      if (!raster.hasCell(k)) {
        ++no_cell;
        continue;
      }
      const double fa = static_cast<double>(angles[k / static_cast<std::size_t>(nss)]) /
                        std::sqrt(std::max(-d.z(), 1e-3)) * raster_on.relief_footprint_scale;
      Terrain::Sampler::SurfaceHit h;
      if (raster.hit(k, d, fa, scene->max_range_m, &h))
        ++hits;
      else
        ++left;
    }
    std::printf("sub-samples: %zu; the raster's crossing %ld, a cell but marched %ld, no cell (marched) %ld, "
                "not descending %ld\n",
                rays.size(), hits, left, no_cell, not_descending);

    // The frames against the march's.
    long differ = 0;
    double worst = 0.0;
    for (int k = 0; k < frames; ++k) {
      const SE3d pose = SE3d::fromYaw(0.0, {k * step, 0, 0});
      scene->ground->beginEpoch();
      const cv::Mat a = with.renderRadiance(pose, 0), b = without.renderRadiance(pose, 0);
      cv::Mat diff;
      cv::absdiff(a, b, diff);
      differ += cv::countNonZero(diff > 1e-6);
      double most = 0.0;
      cv::minMaxLoc(diff, nullptr, &most);
      worst = std::max(worst, most);
    }
    std::printf("%d frames against the march's: %ld of %ld pixels differ by more than 1e-6, the most by %.4f\n",
                frames, differ, static_cast<long>(frames) * cam.width * cam.height, worst);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "raster_stats: %s\n", e.what());
    return 1;
  }
}
