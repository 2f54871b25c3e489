// The renderer's work in vector lanes against the one-by-one code it stands in for: texture
// lookups four points at a time (Terrain::Sampler::albedosEach), flat rows four rays at a time
// (renderFlatRowLanes), and a height-field row's rays and lights four at a time
// (setUpRaysLanes, shadeHitsLanes).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "agrivo/sim/flat_row_packets.h"
#include "agrivo/sim/ground_row_packets.h"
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

// A height-field row's rays set up and its hits' lights prepared in lanes are what
// renderGroundRow computes one by one (with Eigen, as castRays and shade do), to the bit, also
// for a count that is not a multiple of four and for rays that miss.
TEST(GroundLanes, RaysAndLightsAreTheOneByOnes) {
  if (!Terrain::Sampler::packetMarchAvailable()) GTEST_SKIP() << "no AVX2 here: every ray is done one by one";
  auto scene = materialScene("soil");
  Terrain::Sampler sampler(*scene->ground);
  const SE3d T_ws = SE3d::fromYaw(0.7, {2.1, -1.3, 0.0}) * monoMount();
  const Eigen::Matrix3d R = T_ws.rotation();
  const Eigen::Vector3d o = T_ws.translation();
  const Eigen::Vector3d to_sun = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  GroundRowLanes row;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) row.r[3 * i + j] = R(i, j);
  for (int i = 0; i < 3; ++i) {
    row.o[i] = o[i];
    row.to_sun[i] = to_sun[i];
  }
  row.max_range = 12.0;
  row.ambient = 0.27;
  row.sun = 0.81;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  constexpr int n = 61;
  Eigen::Vector3f r[n];
  double angle[n];
  Terrain::Sampler::SurfaceHit g[n];
  for (int i = 0; i < n; ++i) {
    r[i] = Eigen::Vector3f(static_cast<float>(0.6 * uni(rng)), static_cast<float>(0.5 * uni(rng)), 1.f).normalized();
    // Some footprints below the finest texel (level 0) and some beyond the coarsest level.
    angle[i] = i % 13 == 7 ? 50.0 : 9e-4 * (1.0 + 0.3 * uni(rng));
    g[i].t = i % 7 == 3 ? -1.0 : (i % 11 == 5 ? 20.0 : (i % 17 == 9 ? 0.02 : 0.9 + 2.0 * (1.0 + uni(rng))));  // some miss
    g[i].dzdx = 0.8 * uni(rng);
    g[i].dzdy = 0.8 * uni(rng);
  }
  Eigen::Vector3d dirs[n];
  double fa[n], t1[n], irr[n], px[n], py[n];
  int hit[n];
  Terrain::Sampler::Lod lods[n];
  ASSERT_TRUE(setUpRaysLanes(row, r, angle, n, dirs, fa, t1));
  const int m = shadeHitsLanes(row, g, dirs, angle, n, sampler, hit, irr, px, py, lods);
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  int hits = 0, differ = 0;
  for (int i = 0; i < n; ++i) {
    // renderGroundRow's one-by-one set-up and lights.
    const Eigen::Vector3d d = R * r[i].cast<double>();
    differ += !same(dirs[i].x(), d.x()) + !same(dirs[i].y(), d.y()) + !same(dirs[i].z(), d.z());
    differ += !same(fa[i], angle[i] / std::sqrt(std::max(-d.z(), 1e-3)));
    differ += !same(t1[i], d.z() < -1e-12 ? row.max_range : -1.0);
    const double t = g[i].t;
    if (!(t > 0.0 && t < row.max_range)) {
      differ += hit[i] != -1;
      continue;
    }
    ASSERT_EQ(hit[i], hits) << "ray " << i;
    const double inv_len = 1.0 / std::sqrt(g[i].dzdx * g[i].dzdx + g[i].dzdy * g[i].dzdy + 1.0);
    const Eigen::Vector3d nrm(-g[i].dzdx * inv_len, -g[i].dzdy * inv_len, inv_len);
    const Eigen::Vector3d p = o + t * d;
    differ += !same(irr[i], row.ambient + row.sun * std::max(0.0, nrm.dot(to_sun)) * 1.0);
    const double cos_inc = std::max(std::fabs(nrm.dot(d)), 1e-3);
    const Terrain::Sampler::Lod lod = sampler.lodFor(t * angle[i] / std::sqrt(cos_inc));
    differ += lods[hits].level != lod.level || bitsOf(lods[hits].blend) != bitsOf(lod.blend) || lods[hits].two != lod.two;
    differ += !same(px[hits], p.x()) + !same(py[hits], p.y());
    ++hits;
  }
  EXPECT_EQ(m, hits);
  // Every case of lodFor: level 0 (a footprint under the finest texel), the coarsest level, and
  // levels between with the next one blended in.
  int finest = 0, coarsest = 0, blended = 0;
  for (int k = 0; k < m; ++k) {
    finest += lods[k].level == 0 && lods[k].blend == 0.f;
    coarsest += lods[k].level + 1 == sampler.lodLevels() && !lods[k].two;
    blended += lods[k].two;
  }
  EXPECT_GT(finest, 0);
  EXPECT_GT(coarsest, 0);
  EXPECT_GT(blended, m / 2);
  EXPECT_GT(hits, n / 2);
  EXPECT_LT(hits, n);
  EXPECT_EQ(differ, 0);
}

// Frames over relief seen by the tilted camera, whose rows go by sub-sample rows (set up and lit
// in lanes), are the one-by-one code's to the bit, pixel for pixel.
TEST(GroundLanes, FramesAreTheOneByOnes) {
  const Camera cam = monoCamera().scaled(160, 120);
  for (const char* name : {"gravel", "sugar_beet_weeds_uneven"}) {
    auto scene = materialScene(name);
    ASSERT_FALSE(scene->ground->isFlat()) << name;
    for (const double yaw : {0.4, 3.6}) {
      RenderOptions on, off;
      off.packet_march = false;
      const SE3d pose = SE3d::fromYaw(yaw, {1.1, 0.6, 0.0});
      const cv::Mat a = Renderer(scene, cam, monoMount(), on).renderRadiance(pose, 0);
      const cv::Mat b = Renderer(scene, cam, monoMount(), off).renderRadiance(pose, 0);
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << name << ", yaw " << yaw;
    }
  }
}

}  // namespace agrivo::sim::test
