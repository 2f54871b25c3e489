// Flat ground in vector lanes: a pixel's four sub-samples looked up together
// (Terrain::Sampler::albedosEach) and a flat row's pixels rendered four rays at a time
// (renderFlatRowLanes), against the one-by-one code they stand in for.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "agrivo/sim/flat_row_packets.h"
#include "agrivo/sim/material_library.h"
#include "render_fixtures.h"

namespace agrivo::sim::test {
namespace {

std::uint32_t bitsOf(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

}  // namespace

// albedosEach gives albedo()'s values to the bit, for four points in one tile (looked up
// together once it is the current tile of their levels) and across a tile's edge (one by one),
// at one level or several, blended with the next one and not.
TEST(FlatLanes, FourLookupsAreTheOneByOnes) {
  auto scene = analyticScene(7);
  const Terrain& terrain = *scene->ground;
  Terrain::Sampler sampler(terrain), each(terrain);
  each.setPacketMarch(false);
  long checked = 0, differ = 0, levels_apart = 0;
  for (const double footprint : {3e-4, 9e-4, 1.3e-3, 6e-3, 0.03}) {
    const Terrain::Sampler::Lod lod = sampler.lodFor(footprint);
    const double step = 0.5 * footprint;  // sub-samples half a footprint apart
    for (double x0 = -0.3; x0 < 0.3; x0 += 0.0131)
      for (double y0 = -0.2; y0 < 0.2; y0 += 0.0117) {
        // (Each point at its own x and y, as a tilted camera's sub-samples lie: lanes mixed up
        // would not give the same values.)
        const double xs[4] = {x0, x0 + step, x0 + 0.3 * step, x0 + 1.2 * step};
        const double ys[4] = {y0, y0 + 0.2 * step, y0 + step, y0 + 0.9 * step};
        float first[4], again[4], one[4];
        // Every other group with each point at its own footprint (a ground pixel's sub-samples,
        // each seeing its own slope): up to three levels in one group.
        const bool mixed = static_cast<int>(std::lround(x0 / 0.0131)) % 2 != 0;
        Terrain::Sampler::Lod lods[4] = {lod, lod, lod, lod};
        if (mixed)
          for (int k = 1; k < 4; ++k) lods[k] = sampler.lodFor(footprint * (1.0 + 0.9 * k));
        sampler.albedosEach(xs, ys, lods, 4, first);  // from the last group's tile: mostly one by one
        sampler.albedosEach(xs, ys, lods, 4, again);  // now from this group's tile: together
        each.albedosEach(xs, ys, lods, 4, one);
        for (int k = 0; k < 4; ++k) {
          const float ref = each.albedo(xs[k], ys[k], lods[k]);
          levels_apart += mixed && lods[k].level != lods[0].level;
          differ += bitsOf(first[k]) != bitsOf(ref) || bitsOf(again[k]) != bitsOf(ref) || bitsOf(one[k]) != bitsOf(ref);
          ++checked;
        }
      }
  }
  EXPECT_GT(checked, 20000);
  EXPECT_GT(levels_apart, checked / 8);
  EXPECT_EQ(differ, 0) << differ << " of " << checked << " lookups differ";
}

// A flat row's pixels rendered in lanes are the one-by-one code's to the bit, and the pixels
// the lanes leave (a ray outside the lens model or beyond the horizon) are rendered one by one.
TEST(FlatLanes, RowsAreTheOneByOnes) {
  if (!Terrain::Sampler::packetMarchAvailable()) GTEST_SKIP() << "no AVX2 here: every pixel is rendered one by one";
  auto scene = materialScene("concrete");
  const Camera cam = monoCamera().scaled(320, 240);
  const SE3d T_ws = SE3d::fromYaw(2.2, {1.3, -0.4, 0.0}) * monoMount();
  const Eigen::Matrix3d R = T_ws.rotation();
  const Eigen::Vector3d o = T_ws.translation();
  const Rays rays = raysOf(cam, 2);
  FlatRowLanes row;
  row.width = cam.width;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) row.r[3 * i + j] = R(i, j);
  row.ox = o.x();
  row.oy = o.y();
  row.dz0 = scene->ground->flatHeight() - o.z();
  row.max_range = scene->max_range_m;
  row.irradiance = 0.83;
  Terrain::Sampler sampler(*scene->ground), each(*scene->ground);
  each.setPacketMarch(false);
  long rendered = 0, left_total = 0, differ = 0;
  std::vector<float> dst(static_cast<std::size_t>(cam.width), -1.f);
  std::vector<int> left(static_cast<std::size_t>(cam.width));
  for (int v = 0; v < cam.height; ++v) {
    const std::size_t pix0 = static_cast<std::size_t>(v) * cam.width;
    row.rays = &rays.dirs[pix0 * 4];
    row.angles = &rays.angle[pix0];
    std::fill(dst.begin(), dst.end(), -1.f);
    const int n_left = renderFlatRowLanes(row, sampler, dst.data(), left.data());
    ASSERT_GE(n_left, 0);
    left_total += n_left;
    std::vector<bool> is_left(static_cast<std::size_t>(cam.width), false);
    for (int i = 0; i < n_left; ++i) is_left[static_cast<std::size_t>(left[static_cast<std::size_t>(i)])] = true;
    for (int u = 0; u < cam.width; ++u) {
      // The one-by-one code's pixel, as renderFlatRow computes one whose four rays hit.
      double gx[4], gy[4], t_first = 0.0, dz_first = 0.0;
      bool all = true;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3f& r = rays.dirs[(pix0 + u) * 4 + k];
        const double rx = r.x(), ry = r.y(), rz = r.z();
        const double dz = R(2, 0) * rx + R(2, 1) * ry + R(2, 2) * rz;
        const double t = row.dz0 / dz;
        if (!(dz < -1e-12 && t > 0.0 && t <= row.max_range)) all = false;
        gx[k] = o.x() + t * ((R(0, 0) * rx + R(0, 1) * ry) + R(0, 2) * rz);
        gy[k] = o.y() + t * ((R(1, 0) * rx + R(1, 1) * ry) + R(1, 2) * rz);
        if (k == 0) {
          t_first = t;
          dz_first = dz;
        }
      }
      EXPECT_EQ(is_left[static_cast<std::size_t>(u)], !all) << "row " << v << ", pixel " << u;
      if (!all) {
        EXPECT_EQ(dst[static_cast<std::size_t>(u)], -1.f) << "a pixel left is not written";
        continue;
      }
      const auto lod = each.lodFor(t_first * static_cast<double>(rays.angle[pix0 + u]) /
                                   std::sqrt(std::max(-dz_first, 1e-3)));
      double sum = 0.0;
      for (int k = 0; k < 4; ++k) sum += static_cast<double>(each.albedo(gx[k], gy[k], lod)) * row.irradiance;
      differ += bitsOf(dst[static_cast<std::size_t>(u)]) != bitsOf(static_cast<float>(sum * 0.25));
      ++rendered;
    }
  }
  // The mono camera sees the sky above its horizon: rows of pixels left, and more rendered.
  EXPECT_GT(left_total, 1000);
  EXPECT_GT(rendered, 4 * left_total);
  EXPECT_EQ(differ, 0) << differ << " of " << rendered << " pixels differ";
}

// Whole frames over flat ground, in lanes and one by one, under both rigs, at headings that
// sweep the rows towards -x and -y, and under a fisheye whose corners lie outside its model.
TEST(FlatLanes, FramesAreTheOneByOnes) {
  Camera fisheye = monoCamera().scaled(320, 240);
  fisheye.fx = fisheye.fy = 50.0;
  fisheye.model = DistortionModel::kEquidistant;
  fisheye.distortion = {0.02, 0.0, 0.0, 0.0};
  int outside = 0;
  for (int v = 0; v < fisheye.height; v += 8)
    for (int u = 0; u < fisheye.width; u += 8) {
      Eigen::Vector3d ray;
      outside += fisheye.unproject({u, v}, &ray) ? 0 : 1;
    }
  ASSERT_GT(outside, 0) << "the fisheye's corners should lie outside its model";
  Camera down = downCamera();
  down.width = 320;
  down.height = 240;
  down.cx = 159.5;
  down.cy = 119.5;
  struct Rig {
    const char* name;
    Camera cam;
    SE3d mount;
  };
  const Rig rigs[] = {{"tilted", monoCamera().scaled(320, 240), monoMount()},
                      {"downward", down, downMount()},
                      {"fisheye", fisheye, monoMount()}};
  for (const char* name : {"concrete", "tape_floor"}) {
    auto scene = materialScene(name);
    ASSERT_TRUE(scene->ground->isFlat()) << name;
    for (const Rig& rig : rigs)
      for (const double yaw : {0.0, 2.5}) {
        RenderOptions on, off;
        off.packet_march = false;
        const SE3d pose = SE3d::fromYaw(yaw, {-3.7, 1.9, 0.0});
        const cv::Mat a = Renderer(scene, rig.cam, rig.mount, on).renderRadiance(pose, 0);
        const cv::Mat b = Renderer(scene, rig.cam, rig.mount, off).renderRadiance(pose, 0);
        EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << name << ", " << rig.name << ", yaw " << yaw;
      }
  }
}

}  // namespace agrivo::sim::test
