// The lane ray march (Terrain::Sampler::firstHits with setPacketMarch, in four lanes and,
// where the CPU has AVX-512, eight) against the one-by-one march it stands in for.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <string>
#include <vector>

#include "agrivo/sim/material_library.h"
#include "render_fixtures.h"

namespace agrivo::sim::test {
namespace {

struct Agreement {
  long rays = 0, hits = 0, differ = 0;
  long bits_differ = 0;  // rays whose hits are not the same to the bit
  std::uint64_t in_packets = 0;  // rays the four-lane march finished itself
};

// Every sub-sample ray of a frame (2x2, the renderer's order: a pixel's four together), marched
// in chunks of 64 as the renderer does, in `lanes` lanes (4 or 8) and one by one.
Agreement compare(const Scene& scene, const Camera& cam, const SE3d& T_ws, int lanes) {
  constexpr int ss = 2;
  const Eigen::Matrix3d R = T_ws.rotation();
  const Eigen::Vector3d o = T_ws.translation();
  std::vector<Eigen::Vector3d> dirs;
  std::vector<double> angles;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u)
      for (int sy = 0; sy < ss; ++sy)
        for (int sx = 0; sx < ss; ++sx) {
          Eigen::Vector3d ray;
          if (!cam.unproject({u - 0.5 + (sx + 0.5) / ss, v - 0.5 + (sy + 0.5) / ss}, &ray)) continue;
          const Eigen::Vector3d d = R * ray;
          dirs.push_back(d);
          angles.push_back(1.0 / (cam.fx * ss) / std::sqrt(std::max(-d.z(), 1e-3)));
        }
  Terrain::Sampler packed(*scene.ground), each(*scene.ground);
  each.setPacketMarch(false);
  packed.setPacketLanes(lanes);
  Agreement a;
  // Calls of several sizes: more rays than firstHits takes in one chunk (two and a part, so
  // the last is partial), one chunk (the renderer's groups), 64 rays, and fewer than a packet.
  constexpr int kChunk = Terrain::Sampler::kHitsChunk;
  constexpr int kSizes[] = {2 * kChunk + 88, kChunk, 64, 7};
  constexpr int kMost = kSizes[0];
  std::vector<double> t0(kMost, 0.0), t1(kMost, scene.max_range_m);
  std::vector<Terrain::Sampler::SurfaceHit> p(kMost), e(kMost);
  std::size_t base = 0;
  for (std::size_t call = 0; base < dirs.size(); ++call) {
    const int m = static_cast<int>(std::min<std::size_t>(kSizes[call % std::size(kSizes)], dirs.size() - base));
    packed.firstHits(o, dirs.data() + base, m, t0.data(), t1.data(), angles.data() + base, p.data());
    each.firstHits(o, dirs.data() + base, m, t0.data(), t1.data(), angles.data() + base, e.data());
    for (int k = 0; k < m; ++k) {
      ++a.rays;
      if (e[k].t > 0.0) ++a.hits;
      const bool same = (p[k].t < 0.0 && e[k].t < 0.0) ||
                        (std::fabs(p[k].t - e[k].t) < 1e-9 && std::fabs(p[k].dzdx - e[k].dzdx) < 1e-6 &&
                         std::fabs(p[k].dzdy - e[k].dzdy) < 1e-6);
      if (!same) ++a.differ;
      if (std::memcmp(&p[k], &e[k], sizeof p[k]) != 0) ++a.bits_differ;
    }
    base += static_cast<std::size_t>(m);
  }
  a.in_packets = packed.packetRays();
  EXPECT_EQ(each.packetRays(), 0u);
  return a;
}

}  // namespace

// The same crossings, ray for ray, under both seeds' rigs, over relief of several kinds and at
// headings that send the rays towards -x and -y as well (tile edges and level changes, where a
// ray is handed to the one-by-one march, are crossed by many of them); in four lanes, and in
// eight where the CPU has AVX-512.
void expectTheOneByOneMarchs(int lanes) {
  const Camera mono = monoCamera().scaled(320, 240);
  Camera down = downCamera();
  down.width = 320;
  down.height = 240;
  down.cx = 159.5;
  down.cy = 119.5;
  long rays = 0;
  std::uint64_t in_packets = 0;
  for (const char* name : {"soil", "sand", "gravel", "sugar_beet_weeds_uneven", "grass"}) {
    auto scene = materialScene(name);
    for (double yaw : {0.0, 2.5}) {
      const SE3d body = SE3d::fromYaw(yaw, {-3.7, 1.9, 0.0});
      for (const bool tilted : {true, false}) {
        const Agreement a =
            compare(*scene, tilted ? mono : down, body * (tilted ? monoMount() : downMount()), lanes);
        EXPECT_GT(a.hits, a.rays / 2) << name;
        // Most rays are finished by the lane march, those a tile's edge or a level change took
        // out of their packet mostly in packets of four again (firstHits); the rest, 1-7 % (7 %
        // over the 96 mm of the uneven box seen by the tilted camera), by the one-by-one march.
        EXPECT_GT(static_cast<double>(a.in_packets), 0.85 * static_cast<double>(a.rays)) << name;
        rays += a.rays;
        in_packets += a.in_packets;
        std::printf("%d lanes, %-24s %-8s yaw %.1f: %ld rays, %lu finished in packets\n", lanes, name,
                    tilted ? "tilted" : "downward", yaw, a.rays, static_cast<unsigned long>(a.in_packets));
        EXPECT_EQ(a.differ, 0) << lanes << " lanes, " << name << (tilted ? " tilted" : " downward") << ", yaw "
                               << yaw << ": " << a.differ << " of " << a.rays << " rays differ";
        // Each lane does the one-by-one operations (no fused multiply-adds: terrain_packets8.cpp),
        // so the hits are the same to the bit, not only within the tolerances above.
        EXPECT_EQ(a.bits_differ, 0) << lanes << " lanes, " << name << (tilted ? " tilted" : " downward")
                                    << ", yaw " << yaw << ": " << a.bits_differ << " of " << a.rays
                                    << " hits differ in their bits";
      }
    }
  }
  EXPECT_GT(static_cast<double>(in_packets), 0.9 * static_cast<double>(rays));
}

TEST(PacketMarch, HitsAreTheOneByOneMarchs) {
  if (!Terrain::Sampler::packetMarchAvailable()) GTEST_SKIP() << "no AVX2 here: every ray is marched one by one";
  expectTheOneByOneMarchs(4);
}

TEST(PacketMarch, EightLaneHitsAreTheOneByOneMarchs) {
  if (!Terrain::Sampler::eightLanesAvailable()) GTEST_SKIP() << "no AVX-512 here: the march takes four lanes";
  expectTheOneByOneMarchs(8);
}

// Frames rendered with the lane march (four lanes, and the default, eight where the CPU has
// AVX-512) are the one-by-one march's, pixel for pixel.
TEST(PacketMarch, FramesAreTheOneByOneMarchs) {
  if (!Terrain::Sampler::packetMarchAvailable()) GTEST_SKIP() << "no AVX2 here: every ray is marched one by one";
  auto scene = materialScene("soil");
  const Camera cam = monoCamera().scaled(320, 240);
  RenderOptions on, four, off;
  four.packet_lanes = 4;
  off.packet_march = false;
  const SE3d pose = SE3d::fromYaw(0.3, {0.4, -0.2, 0.0});
  const cv::Mat a = Renderer(scene, cam, monoMount(), on).renderRadiance(pose, 0);
  const cv::Mat b = Renderer(scene, cam, monoMount(), off).renderRadiance(pose, 0);
  const cv::Mat c = Renderer(scene, cam, monoMount(), four).renderRadiance(pose, 0);
  // The same hits to the bit, so the same pixels to the bit.
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(c, b, cv::NORM_INF), 0.0);
}

TEST(PacketMarch, LanesAreFourOrEight) {
  RenderOptions o;
  std::string why;
  EXPECT_TRUE(o.Check(&why));
  o.packet_lanes = 4;
  EXPECT_TRUE(o.Check(&why));
  o.packet_lanes = 16;
  EXPECT_FALSE(o.Check(&why));
  EXPECT_NE(why.find("packet_lanes"), std::string::npos) << why;
}

}  // namespace agrivo::sim::test
