// Renders a few frames of one material on one core, as bench_render does, and prints the best
// frame time after the first two and a hash of the radiance images: a program (not a Google
// Benchmark) whose work is fixed, so that callgrind's instruction counts can be compared between
// versions.
//
//   build/bin/render_frames MATERIAL [FRAMES=3] [tilted|down] [packets=1|0|4] [RASTER_VERTICES=8]
//
// Instructions a frame, without the first frames' cold tile cache: run it under
// `valgrind --tool=callgrind` with 6 and with 2 frames and divide the difference by 4.
// Seed 000's tilted mono rig (the default) or seed 001's downward camera, 640x480 at 2x2,
// moving 11 mm (tilted) or 10 mm (down) a frame along x.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/renderer.h"

int main(int argc, char** argv) {
  using namespace agrivo;
  using namespace agrivo::sim;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::printf("usage: render_frames MATERIAL [FRAMES=3] [tilted|down] [packets=1|0|4] [RASTER_VERTICES=8]\n"
                "  packets: 1 the lane march at its widest (default), 4 four lanes only, 0 one by one\n"
                "  RASTER_VERTICES: the raster's max_vertices_per_sample (RenderOptions::raster; the\n"
                "    default 8 draws the tilted camera's levels too, 1 marches its rays)\n");
    return argc < 2 ? 2 : 0;
  }
  try {
    const std::string material = argv[1];
    const int frames = argc > 2 ? std::atoi(argv[2]) : 3;
    const bool down = argc > 3 && std::string(argv[3]) == "down";
    const int packets_arg = argc > 4 ? std::atoi(argv[4]) : 1;
    const bool packets = packets_arg != 0;
    const double default_vertices = GroundRasterOptions().max_vertices_per_sample;
    const double raster_vertices = argc > 5 ? std::atof(argv[5]) : default_vertices;
    if (frames < 1) throw std::invalid_argument("FRAMES must be >= 1");
    auto scene = std::make_shared<Scene>();
    scene->ground = std::make_shared<Terrain>(makeMaterial(material, 1));
    RenderOptions opt;
    opt.threads = 1;
    opt.packet_march = packets;
    opt.packet_lanes = packets_arg == 4 ? 4 : 8;
    opt.raster.max_vertices_per_sample = raster_vertices;
    const double f = down ? 574.0 : 535.0;
    const Camera cam = Camera::pinhole(640, 480, f, f, 319.5, 239.5);
    const SE3d T_BS = down ? cameraMountPose(0, 0, 0.453, kPi / 2) : cameraMountPose(0.2, 0, 0.9, deg2rad(20));
    Renderer renderer(scene, cam, T_BS, opt);
    const double step = down ? 0.01 : 0.011;
    double best_ms = -1.0;
    std::uint64_t hash = 1469598103934665603ull;  // FNV-1a over the images' bytes
    for (int k = 0; k < frames; ++k) {
      scene->ground->beginEpoch();
      const auto t0 = std::chrono::steady_clock::now();
      const cv::Mat img = renderer.renderRadiance(SE3d::fromYaw(0.0, {k * step, 0, 0}), 0);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      // (The first two frames fill the tile cache: timed only when there are no others.)
      if (k >= std::min(2, frames - 1) && (best_ms < 0.0 || ms < best_ms)) best_ms = ms;
      for (int v = 0; v < img.rows; ++v) {
        const unsigned char* p = img.ptr<unsigned char>(v);
        for (std::size_t i = 0; i < img.cols * img.elemSize(); ++i) {
          hash ^= p[i];
          hash *= 1099511628211ull;
        }
      }
    }
    const std::string raster =
        raster_vertices == default_vertices ? "" : ", raster vertices " + std::to_string(raster_vertices).substr(0, 6);
    std::printf("%s %s, %d frames, packets %s%s: best %.1f ms a frame, image hash %016llx\n", material.c_str(),
                down ? "down" : "tilted", frames, !packets ? "off" : packets_arg == 4 ? "in 4 lanes" : "on",
                raster.c_str(), best_ms, static_cast<unsigned long long>(hash));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "render_frames: %s\n", e.what());
    return 1;
  }
  return 0;
}
