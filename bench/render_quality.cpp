// How far a frame rendered with 2x2 sub-samples lies from the same frame rendered with more
// (the reference), as the relief's level changes (RenderOptions::relief_footprint_scale): the
// image quality a coarser relief gives away for its speed.
//
//   build/bin/render_quality MATERIAL [REF_SS=4] [tilted|down] [SCALE ...]
//
// Each rendering takes a fresh scene of MATERIAL (seed 1) and renders four frames moving along
// x (11 mm a frame tilted, 10 mm down, as render_frames), on one core; the fourth is compared
// and timed (so its time includes that frame's new tiles: one run, noisy). The reference is
// the fourth frame at REF_SS x REF_SS sub-samples and the scale 1. The error is the rms of the
// radiance difference times 255 (grey levels where radiance 1 is white), over the image and
// over bands of 80 rows. SCALEs default to 0.70710678 1 1.41421356 2 4.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "agrivo/camera/ground_plane.h"
#include "agrivo/geometry/angles.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/renderer.h"

int main(int argc, char** argv) {
  using namespace agrivo;
  using namespace agrivo::sim;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::printf("usage: render_quality MATERIAL [REF_SS=4] [tilted|down] [SCALE ...]\n"
                "  the 2x2 frame's rms error (x 255) against REF_SS x REF_SS sub-samples, for each\n"
                "  relief_footprint_scale (default 0.70710678 1 1.41421356 2 4)\n");
    return argc < 2 ? 2 : 0;
  }
  try {
    const std::string material = argv[1];
    const int ref_ss = argc > 2 ? std::atoi(argv[2]) : 4;
    const bool down = argc > 3 && std::string(argv[3]) == "down";
    std::vector<double> scales;
    for (int i = 4; i < argc; ++i) scales.push_back(std::atof(argv[i]));
    if (scales.empty()) scales = {0.70710678, 1.0, 1.41421356, 2.0, 4.0};
    const double f = down ? 574.0 : 535.0;
    const Camera cam = Camera::pinhole(640, 480, f, f, 319.5, 239.5);
    const SE3d T_BS = down ? cameraMountPose(0, 0, 0.453, kPi / 2) : cameraMountPose(0.2, 0, 0.9, deg2rad(20));
    const double step = down ? 0.01 : 0.011;
    // The fourth frame at ss x ss sub-samples and the relief's scale, and its time.
    auto render = [&](int ss, double scale, double* ms) {
      auto scene = std::make_shared<Scene>();
      scene->ground = std::make_shared<Terrain>(makeMaterial(material, 1));
      RenderOptions opt;
      opt.supersampling = ss;
      opt.relief_footprint_scale = scale;
      const Renderer renderer(scene, cam, T_BS, opt);
      cv::Mat img;
      for (int k = 0; k < 4; ++k) {
        scene->ground->beginEpoch();
        const auto t0 = std::chrono::steady_clock::now();
        img = renderer.renderRadiance(SE3d::fromYaw(0.0, {k * step, 0, 0}), 0);
        *ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      }
      return img;
    };
    double ms = 0.0;
    const cv::Mat ref = render(ref_ss, 1.0, &ms);
    std::printf("%s %s, reference %dx%d: %.1f ms\n", material.c_str(), down ? "down" : "tilted", ref_ss, ref_ss, ms);
    constexpr int kBand = 80;
    const int bands = (cam.height + kBand - 1) / kBand;
    struct Row {
      double scale, ms, rms;
      std::vector<double> bands;
    };
    std::vector<Row> rows;
    double rms_one = -1.0;
    for (const double scale : scales) {
      const cv::Mat img = render(2, scale, &ms);
      std::vector<double> band_sum(static_cast<std::size_t>(bands), 0.0);
      for (int v = 0; v < img.rows; ++v)
        for (int u = 0; u < img.cols; ++u) {
          const double e = 255.0 * static_cast<double>(img.at<float>(v, u) - ref.at<float>(v, u));
          band_sum[static_cast<std::size_t>(v / kBand)] += e * e;
        }
      Row r{scale, ms, 0.0, {}};
      double sum = 0.0;
      for (int b = 0; b < bands; ++b) {
        const int band_rows = std::min(kBand, img.rows - b * kBand);
        sum += band_sum[static_cast<std::size_t>(b)];
        r.bands.push_back(std::sqrt(band_sum[static_cast<std::size_t>(b)] / (static_cast<double>(band_rows) * img.cols)));
      }
      r.rms = std::sqrt(sum / static_cast<double>(img.total()));
      if (scale == 1.0) rms_one = r.rms;
      rows.push_back(r);
    }
    for (const Row& r : rows) {
      std::printf("2x2, relief scale %.2f: %.1f ms, rms %.3f", r.scale, r.ms, r.rms);
      if (rms_one > 0.0) std::printf(" (%.2f of scale 1)", r.rms / rms_one);
      std::printf(", by %d-row bands:", kBand);
      for (const double b : r.bands) std::printf(" %.3f", b);
      std::printf("\n");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "render_quality: %s\n", e.what());
    return 1;
  }
  return 0;
}
