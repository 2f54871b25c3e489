// GroundRaster (rasterized visibility of a height field) against the ray march it stands in for.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "agrivo/sim/ground_raster.h"
#include "agrivo/sim/material_library.h"
#include "render_fixtures.h"

namespace agrivo::sim::test {
namespace {

struct Agreement {
  long samples = 0, covered = 0, same = 0, differ = 0;
};

// Every sub-sample's hit from the raster, where it gives one, against the march's.
Agreement compare(const Scene& scene, const Camera& cam, const SE3d& T_ws, const GroundRasterOptions& options) {
  constexpr int ss = 2;
  const Rays rays = raysOf(cam, ss);
  GroundRaster raster(options);
  const Eigen::Matrix3d R = T_ws.rotation();
  const Eigen::Vector3d o = T_ws.translation();
  raster.build(*scene.ground, cam, R, o, rays.dirs.data(), rays.angle.data(), ss, scene.max_range_m);
  Terrain::Sampler sampler(*scene.ground);
  Agreement a;
  for (std::size_t k = 0; k < rays.dirs.size(); ++k) {
    if (std::isnan(rays.dirs[k].z())) continue;
    ++a.samples;
    const Eigen::Vector3d d = R * rays.dirs[k].cast<double>();
    const double fa = static_cast<double>(rays.angle[k / (ss * ss)]) / std::sqrt(std::max(-d.z(), 1e-3));
    Terrain::Sampler::SurfaceHit h;
    if (!raster.hit(k, d, fa, scene.max_range_m, &h)) continue;
    ++a.covered;
    const Terrain::Sampler::SurfaceHit m = sampler.firstHit(o, d, 0.0, scene.max_range_m, fa);
    if (m.t > 0.0 && std::fabs(h.t - m.t) < 1e-9 && std::fabs(h.dzdx - m.dzdx) < 1e-6 && std::fabs(h.dzdy - m.dzdy) < 1e-6)
      ++a.same;
    else
      ++a.differ;
  }
  return a;
}

// The middle of seed 001's camera (its focal length, 320 x 240), or seed 000's tilted camera at
// half resolution; and its mount yawed and moved off the origin.
Camera halfCamera(bool down) {
  if (!down) return monoCamera().scaled(320, 240);
  Camera cam = downCamera();
  cam.width = 320;
  cam.height = 240;
  cam.cx = 159.5;
  cam.cy = 119.5;
  return cam;
}
SE3d yawedMount(bool down) { return SE3d::fromYaw(0.4, {0.31, -0.17, 0.0}) * (down ? downMount() : monoMount()); }

// Every level of the tilted half-resolution view drawn: its finest holds 9 vertices a
// sub-sample and sugar beet's fourth overlaps 25 times over, just past the limits the renderer
// draws under (the hits are compared where there are cells).
void drawEveryLevel(GroundRasterOptions* o) {
  o->max_vertices_per_sample = 16.0;
  o->max_box_samples_per_sample = 48.0;
}

}  // namespace

// Under the downward rig, the raster finds nearly every sub-sample's cell, and its hits are
// the march's (the same crossing to 1e-9 m and the same gradient): 0-2 rays in 300,000
// differ on these materials. That rests on splitting each cell along the diagonal that keeps
// its triangles above its surface: split always along one diagonal, the triangles miss the
// top of cells whose surface bulges above them, and on grass's blades 238 rays in 300,000
// see a cell behind.
TEST(GroundRaster, HitsAreTheMarchsUnderTheDownwardRig) {
  // The middle of seed 001's camera (its focal length, so its footprints and levels).
  Camera cam = downCamera();
  cam.width = 320;
  cam.height = 240;
  cam.cx = 159.5;
  cam.cy = 119.5;
  long differ = 0, differ_one_diagonal = 0;
  // (Sand's texels are finer than the sub-samples: the raster leaves it to the march.)
  for (const char* name : {"soil", "sugar_beet", "sugar_beet_weeds_uneven", "grass", "weeds", "gravel"}) {
    auto scene = materialScene(name);
    const SE3d T_ws = SE3d::fromYaw(0.4, {0.31, -0.17, 0.0}) * downMount();
    const Agreement a = compare(*scene, cam, T_ws, GroundRasterOptions());
    EXPECT_GT(a.covered, 0.95 * static_cast<double>(a.samples)) << name;
    EXPECT_LE(static_cast<double>(a.differ), 1e-5 * static_cast<double>(a.covered)) << name << ": " << a.differ;
    differ += a.differ;
    GroundRasterOptions one_diagonal;
    one_diagonal.conservative_diagonal = false;
    const long d1 = compare(*scene, cam, T_ws, one_diagonal).differ;
    // The figures docs/simulator.md quotes.
    std::printf("%-24s %ld sub-samples, %ld with a cell; differing from the march: %ld (one diagonal: %ld)\n", name,
                a.samples, a.covered, a.differ, d1);
    differ_one_diagonal += d1;
  }
  EXPECT_GT(differ_one_diagonal, 10 * differ + 10) << differ_one_diagonal << " against " << differ;
}

// A tilted camera uses each level at its own footprint, about 3 vertices a sub-sample: the
// raster draws those levels too (cells of up to 2 x 2 sub-samples in vector lanes), and its
// hits are the march's; limited to cells larger than a sub-sample, it leaves every ray to the
// march, and the frame is the march's to the bit.
TEST(GroundRaster, DrawsTheTiltedRigsLevelsUnlessLimitedToLargeCells) {
  auto scene = analyticScene(3, 0.08);
  const Camera cam = monoCamera().scaled(320, 240);
  const Agreement a = compare(*scene, cam, monoMount(), GroundRasterOptions());
  EXPECT_GT(a.covered, a.samples / 2) << a.covered << " of " << a.samples;
  EXPECT_LE(static_cast<double>(a.differ), 1e-4 * static_cast<double>(a.covered)) << a.differ;
  GroundRasterOptions large_cells;
  large_cells.max_vertices_per_sample = 1.0;
  EXPECT_EQ(compare(*scene, cam, monoMount(), large_cells).covered, 0);
  RenderOptions on, limited, off;
  limited.raster = large_cells;
  off.raster_ground = false;
  const cv::Mat x = Renderer(scene, cam, monoMount(), on).renderRadiance(SE3d(), 0);
  const cv::Mat y = Renderer(scene, cam, monoMount(), off).renderRadiance(SE3d(), 0);
  const cv::Mat z = Renderer(scene, cam, monoMount(), limited).renderRadiance(SE3d(), 0);
  EXPECT_EQ(cv::norm(z, y, cv::NORM_INF), 0.0);
  cv::Mat diff;
  cv::absdiff(x, y, diff);
  const int changed = cv::countNonZero(diff > 1e-6);
  EXPECT_LE(changed, 3) << changed << " pixels differ";
}

// Grass seen from the side: its blades' cells overlap many times over, and the raster leaves
// its levels to the march (GroundRasterOptions::max_box_samples_per_sample); allowed to, it
// draws them, and its hits are still the march's.
TEST(GroundRaster, LeavesOverlappingLevelsToTheMarch) {
  auto scene = materialScene("grass");
  const Camera cam = monoCamera().scaled(320, 240);
  const Agreement a = compare(*scene, cam, monoMount(), GroundRasterOptions());
  EXPECT_EQ(a.covered, 0);
  GroundRasterOptions any_overlap;
  any_overlap.max_box_samples_per_sample = 1e9;
  const Agreement b = compare(*scene, cam, monoMount(), any_overlap);
  EXPECT_GT(b.covered, b.samples / 2) << b.covered << " of " << b.samples;
  EXPECT_LE(static_cast<double>(b.differ), 1e-3 * static_cast<double>(b.covered)) << b.differ;
}

// Allowed more vertices per sub-sample, the raster draws the tilted camera's levels too, each
// where its footprint asks for it, and a ray takes its cell from the grid of its own level:
// the hits are still the march's.
TEST(GroundRaster, SeveralLevelsGiveTheMarchsHits) {
  auto scene = materialScene("soil");
  const Camera cam = monoCamera().scaled(320, 240);
  GroundRasterOptions options;
  options.max_vertices_per_sample = 8.0;
  const Rays rays = raysOf(cam, 2);
  GroundRaster raster(options);
  raster.build(*scene->ground, cam, monoMount().rotation(), monoMount().translation(), rays.dirs.data(),
               rays.angle.data(), 2, scene->max_range_m);
  EXPECT_GE(raster.levelsDrawn(), 2u);
  const Agreement a = compare(*scene, cam, monoMount(), options);
  EXPECT_GT(a.covered, a.samples / 2) << a.covered << " of " << a.samples;
  EXPECT_LE(static_cast<double>(a.differ), 1e-4 * static_cast<double>(a.covered)) << a.differ;
}

// Frames rendered with the raster are the march's (no pixel differs by 1e-6 here), also with
// a box standing on the ground and in two threads (which share one frame's raster).
TEST(GroundRaster, FramesAreTheMarchsButForAFewPixels) {
  auto scene = materialScene("sugar_beet_weeds_uneven");
  BoxObject box;
  box.name = "post";
  box.min_w = {0.02, 0.02, -0.3};
  box.max_w = {0.08, 0.06, 0.2};
  box.albedo = 0.8;
  scene->boxes.push_back(box);
  const Camera cam = downCamera();
  RenderOptions on, off, two;
  off.raster_ground = false;
  two.threads = 2;
  const SE3d pose = SE3d::fromYaw(-0.2, {0.05, 0.02, 0.0});
  const cv::Mat a = Renderer(scene, cam, downMount(), on).renderRadiance(pose, 0);
  const cv::Mat b = Renderer(scene, cam, downMount(), off).renderRadiance(pose, 0);
  const cv::Mat c = Renderer(scene, cam, downMount(), two).renderRadiance(pose, 0);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const int changed = cv::countNonZero(diff > 1e-6);
  EXPECT_LE(changed, 3) << changed << " pixels differ";
  EXPECT_EQ(cv::norm(a, c, cv::NORM_INF), 0.0);
}

// The far field of seed 000's tilted camera at full resolution, where the raster draws coarse
// levels (sugar beet's by default, soil's with a lower GroundRasterOptions::min_fraction): no
// hit differs from the march's. A grid covers the ground its level's sparse rays see; a ray
// between them, near the edge of its level's rows, may enter the relief outside its grid and
// cross an undrawn cell there first, and hit() then leaves it to the march. Without that
// check, 17 rays over soil crossed a clod behind the march's crossing (none over sugar beet
// in this view).
TEST(GroundRaster, ARayEnteringTheReliefOutsideItsGridIsMarched) {
  for (const char* material : {"soil", "sugar_beet"}) {
    auto scene = materialScene(material);
    const Camera cam = monoCamera();
    const SE3d T_ws = monoMount();
    constexpr int ss = 2;
    const Rays rays = raysOf(cam, ss);
    GroundRasterOptions options;
    if (std::string(material) == "soil") options.min_fraction = 0.02;
    GroundRaster raster(options);
    const Eigen::Matrix3d R = T_ws.rotation();
    const Eigen::Vector3d o = T_ws.translation();
    raster.build(*scene->ground, cam, R, o, rays.dirs.data(), rays.angle.data(), ss, scene->max_range_m);
    ASSERT_GE(raster.levelsDrawn(), 7u) << material;  // (levels 0 .. 6 and more: the far field's too)
    Terrain::Sampler sampler(*scene->ground);
    long covered = 0, differ = 0;
    // The upper half of the image: the far field and its coarse levels.
    for (std::size_t k = 0; k < rays.dirs.size() / 2; ++k) {
      if (std::isnan(rays.dirs[k].z())) continue;
      const Eigen::Vector3d d = R * rays.dirs[k].cast<double>();
      const double fa = static_cast<double>(rays.angle[k / (ss * ss)]) / std::sqrt(std::max(-d.z(), 1e-3));
      Terrain::Sampler::SurfaceHit h;
      if (!raster.hit(k, d, fa, scene->max_range_m, &h)) continue;
      ++covered;
      const Terrain::Sampler::SurfaceHit m = sampler.firstHit(o, d, 0.0, scene->max_range_m, fa);
      if (!(std::fabs(h.t - m.t) < 1e-9 && std::fabs(h.dzdx - m.dzdx) < 1e-6 && std::fabs(h.dzdy - m.dzdy) < 1e-6))
        ++differ;
    }
    EXPECT_GT(covered, static_cast<long>(rays.dirs.size() / 4)) << material;
    EXPECT_EQ(differ, 0) << material;
  }
}

// build() with its cells set up sixteen at a time (AVX-512) or eight (AVX2), where the CPU
// can, finds the same cells as one by one, and hits() eight or four rays at a time gives
// hit()'s hits to the bit and leaves the same rays to the march, in the same order: under the
// downward rig and over the tilted one's several levels.
TEST(GroundRaster, PacketHitsAreTheOneByOneHits) {
  if (!Terrain::Sampler::packetMarchAvailable()) GTEST_SKIP() << "no AVX2 here: the raster works one by one";
  struct Case {
    const char* material;
    bool down;
  };
  for (const int widest : {16, 8})
  for (const Case& c : {Case{"soil", true}, Case{"sugar_beet_weeds_uneven", true}, Case{"gravel", true},
                        Case{"soil", false}, Case{"sugar_beet", false}}) {
    auto scene = materialScene(c.material);
    const Camera cam = halfCamera(c.down);
    const SE3d T_ws = yawedMount(c.down);
    GroundRasterOptions each_options, packet_options;
    each_options.packets = false;
    packet_options.widest_lanes = widest;
    drawEveryLevel(&each_options);
    drawEveryLevel(&packet_options);
    constexpr int ss = 2;
    const Rays rays = raysOf(cam, ss);
    const Eigen::Matrix3d R = T_ws.rotation();
    GroundRaster each(each_options), packet(packet_options);
    each.build(*scene->ground, cam, R, T_ws.translation(), rays.dirs.data(), rays.angle.data(), ss, scene->max_range_m);
    packet.build(*scene->ground, cam, R, T_ws.translation(), rays.dirs.data(), rays.angle.data(), ss,
                 scene->max_range_m);
    if (!c.down) {
      EXPECT_GE(packet.levelsDrawn(), 2u);
    }
    EXPECT_GT(packet.covered(), rays.dirs.size() / 4) << c.material;
    EXPECT_TRUE(packet.sameCells(each)) << c.material;
    // The rays in chunks of 61 (not a multiple of four), some with an empty range.
    constexpr int kChunk = 61;
    long found = 0, left_total = 0;
    for (std::size_t k0 = 0; k0 < rays.dirs.size(); k0 += kChunk) {
      const int n = static_cast<int>(std::min<std::size_t>(kChunk, rays.dirs.size() - k0));
      std::size_t samples[kChunk];
      Eigen::Vector3d dirs[kChunk];
      double angles[kChunk], t_ends[kChunk];
      for (int i = 0; i < n; ++i) {
        const std::size_t k = k0 + static_cast<std::size_t>(i);
        samples[i] = k;
        dirs[i] = R * rays.dirs[k].cast<double>();
        angles[i] = static_cast<double>(rays.angle[k / (ss * ss)]) / std::sqrt(std::max(-dirs[i].z(), 1e-3));
        t_ends[i] = i % 17 == 5 ? -1.0 : (i % 13 == 3 ? 0.3 : scene->max_range_m);
      }
      Terrain::Sampler::SurfaceHit a[kChunk], b[kChunk];
      int left_a[kChunk], left_b[kChunk];
      const int na = each.hits(samples, dirs, angles, t_ends, n, a, left_a);
      const int nb = packet.hits(samples, dirs, angles, t_ends, n, b, left_b);
      ASSERT_EQ(na, nb) << c.material << " at " << k0;
      for (int i = 0; i < na; ++i) ASSERT_EQ(left_a[i], left_b[i]) << c.material << " at " << k0;
      std::vector<bool> marched(static_cast<std::size_t>(n), false);
      for (int i = 0; i < na; ++i) marched[static_cast<std::size_t>(left_a[i])] = true;
      for (int i = 0; i < n; ++i) {
        if (marched[static_cast<std::size_t>(i)]) continue;
        ASSERT_EQ(std::memcmp(&a[i], &b[i], sizeof a[i]), 0)
            << c.material << " ray " << k0 + static_cast<std::size_t>(i) << ": " << a[i].t << " against " << b[i].t;
        if (a[i].t > 0.0) ++found;
      }
      left_total += na;
    }
    // Most rays found by the raster under the downward rig; many under the tilted one.
    EXPECT_GT(found, static_cast<long>(rays.dirs.size() / (c.down ? 2 : 4))) << c.material;
    std::printf("%-24s %s, %d lanes: %ld hits, %ld left to the march\n", c.material, c.down ? "down" : "tilted",
                widest, found, left_total);
  }
}

// Leaving out the triangles that face away from the camera keeps each sub-sample's nearest
// triangle (the ray's first meeting with them faces it), so the raster gives the same hits,
// but for a few rays at the triangles' shared edges: one raster may leave such a ray to the
// march, or find its crossing from a neighbouring cell (the same crossing, its gradient
// rounded otherwise), or, drawing the back faces, start behind the crossing and find a later
// one. Where the two differ, the raster leaving out back faces has the march's hit.
TEST(GroundRaster, LeavingOutBackFacesKeepsTheHits) {
  struct Case {
    const char* material;
    bool down;
  };
  for (const Case& c : {Case{"soil", false}, Case{"sugar_beet", false}, Case{"gravel", false},
                        Case{"sugar_beet_weeds_uneven", true}}) {
    auto scene = materialScene(c.material);
    const Camera cam = halfCamera(c.down);
    const SE3d T_ws = yawedMount(c.down);
    GroundRasterOptions all_options, culled_options;
    all_options.cull_back_faces = false;
    drawEveryLevel(&all_options);
    drawEveryLevel(&culled_options);
    constexpr int ss = 2;
    const Rays rays = raysOf(cam, ss);
    const Eigen::Matrix3d R = T_ws.rotation();
    const Eigen::Vector3d o = T_ws.translation();
    GroundRaster all(all_options), culled(culled_options);
    all.build(*scene->ground, cam, R, o, rays.dirs.data(), rays.angle.data(), ss, scene->max_range_m);
    culled.build(*scene->ground, cam, R, o, rays.dirs.data(), rays.angle.data(), ss, scene->max_range_m);
    Terrain::Sampler sampler(*scene->ground);
    long both = 0, only_one = 0, differ = 0, culled_off_march = 0;
    for (std::size_t k = 0; k < rays.dirs.size(); ++k) {
      if (std::isnan(rays.dirs[k].z())) continue;
      const Eigen::Vector3d d = R * rays.dirs[k].cast<double>();
      const double fa = static_cast<double>(rays.angle[k / (ss * ss)]) / std::sqrt(std::max(-d.z(), 1e-3));
      Terrain::Sampler::SurfaceHit a, b;
      const bool in_all = all.hit(k, d, fa, scene->max_range_m, &a);
      const bool in_culled = culled.hit(k, d, fa, scene->max_range_m, &b);
      if (in_all != in_culled) ++only_one;
      if (!in_all || !in_culled) continue;
      ++both;
      if (std::memcmp(&a, &b, sizeof a) == 0) continue;
      ++differ;
      const Terrain::Sampler::SurfaceHit m = sampler.firstHit(o, d, 0.0, scene->max_range_m, fa);
      if (!(std::fabs(b.t - m.t) < 1e-9 && std::fabs(b.dzdx - m.dzdx) < 1e-6 && std::fabs(b.dzdy - m.dzdy) < 1e-6))
        ++culled_off_march;
    }
    std::printf("%-24s %s: %ld hits from both (%ld differ), %ld from one only, %ld of the culled off the march's\n",
                c.material, c.down ? "down" : "tilted", both, differ, only_one, culled_off_march);
    EXPECT_GT(both, static_cast<long>(rays.dirs.size() / 2)) << c.material;
    EXPECT_EQ(culled_off_march, 0) << c.material;
    // (At most 1 ray in 10,000 found by one raster only, or differing.)
    EXPECT_LE(only_one + differ, both / 10000) << c.material;
  }
}

TEST(GroundRaster, FlatGroundAndUnknownSamplesAreLeftToTheMarch) {
  auto flat = analyticScene(5);
  const Camera cam = downCamera().scaled(160, 120);
  const Rays rays = raysOf(cam, 2);
  GroundRaster raster;
  const SE3d T_ws = downMount();
  raster.build(*flat->ground, cam, T_ws.rotation(), T_ws.translation(), rays.dirs.data(), rays.angle.data(), 2,
               flat->max_range_m);
  EXPECT_EQ(raster.covered(), 0u);
  Terrain::Sampler::SurfaceHit h;
  EXPECT_FALSE(raster.hit(0, Eigen::Vector3d(0, 0, -1), 1e-3, 10.0, &h));
  EXPECT_FALSE(raster.hit(rays.dirs.size() + 10, Eigen::Vector3d(0, 0, -1), 1e-3, 10.0, &h));
}

// From a camera above the relief by at least its depth (Terrain::oneLevelPerRay), a ray
// crosses the height field at one level all through the relief: the one its footprint asks
// for at the relief's middle height. The march's crossings, over rays whose footprint asks
// for two levels within the relief (where the march used to go coarser along the ray), are
// the first crossings of that level's bilinear surface (Sampler::height) found by stepping
// along the ray by a fiftieth of a texel and bisecting; of the other level's, far fewer.
TEST(GroundRaster, ARayFromAboveCrossesTheReliefAtOneLevel) {
  auto scene = materialScene("sugar_beet");
  const Terrain& terrain = *scene->ground;
  const Camera cam = monoCamera().scaled(160, 120);
  const SE3d T_ws = monoMount();
  const Eigen::Vector3d o = T_ws.translation();
  ASSERT_TRUE(terrain.oneLevelPerRay(o.z()));
  const Rays rays = raysOf(cam, 2);
  Terrain::Sampler sampler(terrain);
  // The first crossing of level l's surface over [t0, t1] (-1: none).
  auto crossing = [&](const Eigen::Vector3d& d, int l, double t0, double t1) {
    const double texel = terrain.finestTexel() * std::ldexp(1.0, l);
    const double dt = texel / 50.0 / std::max(std::hypot(d.x(), d.y()), 1e-9);
    auto below = [&](double t) {
      const Eigen::Vector3d p = o + t * d;
      return p.z() <= static_cast<double>(sampler.height(p.x(), p.y(), l));
    };
    for (double t = t0; t < t1; t += dt) {
      if (!below(std::min(t + dt, t1))) continue;
      double lo = t, hi = std::min(t + dt, t1);
      if (below(lo)) return lo;
      for (int i = 0; i < 60; ++i) (below(0.5 * (lo + hi)) ? hi : lo) = 0.5 * (lo + hi);
      return hi;
    }
    return -1.0;
  };
  long spanning = 0, at_its_level = 0, at_the_other = 0;
  for (std::size_t k = 0; k < rays.dirs.size() && spanning < 400; k += 7) {
    const Eigen::Vector3d d = T_ws.rotation() * rays.dirs[k].cast<double>();
    if (!(d.z() < -0.05)) continue;
    const double fa = static_cast<double>(rays.angle[k / 4]) / std::sqrt(-d.z());
    const double t_top = (terrain.maxHeight() - o.z()) / d.z(), t_bot = (terrain.minHeight() - o.z()) / d.z();
    const int top = static_cast<int>(sampler.levelFor(t_top * fa)), bottom = static_cast<int>(sampler.levelFor(t_bot * fa));
    if (top == bottom) continue;
    ++spanning;
    const int l = static_cast<int>(sampler.levelFor((terrain.levelHeight() - o.z()) / d.z() * fa));
    const double t = sampler.firstHit(o, d, 0.0, scene->max_range_m, fa).t;
    if (std::fabs(crossing(d, l, t_top, t_bot) - t) < 1e-6) ++at_its_level;
    if (std::fabs(crossing(d, l == top ? bottom : top, t_top, t_bot) - t) < 1e-6) ++at_the_other;
  }
  std::printf("%ld rays over two levels: %ld cross at their level, %ld where the other level is\n", spanning,
              at_its_level, at_the_other);
  ASSERT_GE(spanning, 100);
  EXPECT_GE(at_its_level, spanning * 99 / 100);
  EXPECT_LT(at_the_other, spanning / 2);
}

// From lower down (a camera among the plants, or a point on the ground), the march's level
// goes coarser along a ray: the raster, which gives each sub-sample the cells of one level,
// draws nothing, and every ray is marched. Raised by the relief's depth, it draws.
TEST(GroundRaster, LeavesACameraWithinTwiceTheReliefsDepthToTheMarch) {
  auto scene = materialScene("sugar_beet");
  const Terrain& terrain = *scene->ground;
  const Camera cam = monoCamera().scaled(160, 120);
  const Rays rays = raysOf(cam, 2);
  const double depth = terrain.maxHeight() - terrain.minHeight();
  for (const double above : {0.5 * depth, 1.5 * depth}) {
    const SE3d T_ws = cameraMountPose(0.2, 0.0, terrain.maxHeight() + above, deg2rad(20.0));
    ASSERT_EQ(terrain.oneLevelPerRay(T_ws.translation().z()), above > depth);
    GroundRasterOptions options;
    options.max_vertices_per_sample = 16.0;
    GroundRaster raster(options);
    raster.build(terrain, cam, T_ws.rotation(), T_ws.translation(), rays.dirs.data(), rays.angle.data(), 2,
                 scene->max_range_m);
    EXPECT_EQ(raster.drawn(), above > depth) << above;
    EXPECT_EQ(raster.covered() > 0, above > depth) << above;
  }
}

}  // namespace agrivo::sim::test
