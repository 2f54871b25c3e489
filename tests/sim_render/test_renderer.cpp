#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "agrivo/core/error.h"
#include "agrivo/sim/ground_raster.h"

#include "ecc_shift.h"
#include "render_fixtures.h"

namespace agrivo::sim::test {
namespace {

cv::Mat toDouble(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  return d;
}

using agrivo::test::shiftBetween;  // ecc_shift.h

// Refines a residual shift by NCC over a fine grid: the peak of NCC(a, b shifted by s).
double nccAt(const cv::Mat& a, const cv::Mat& b) {
  cv::Scalar ma, sa, mb, sb;
  cv::meanStdDev(a, ma, sa);
  cv::meanStdDev(b, mb, sb);
  cv::Mat da = toDouble(a) - ma[0], db = toDouble(b) - mb[0];
  return da.dot(db) / (sa[0] * sb[0] * a.total());
}

}  // namespace

TEST(Renderer, DownwardCameraSeesKnownShift) {
  // A flat textured plane seen by the downward camera moved by 10 mm shifts by f * 0.01 / h px.
  auto scene = analyticScene(7);
  Renderer r(scene, downCamera(), downMount());
  const cv::Mat a = r.renderRadiance(SE3d(), 0);
  const cv::Mat b = r.renderRadiance(SE3d::fromYaw(0.0, {0.01, 0.0, 0.0}), 0);
  // Forward motion (+x_B = image up) moves the ground towards the image bottom (+v).
  const double expected = 574.0 * 0.01 / 0.453;
  const cv::Rect roi(160, 100, 320, 240);
  // b(p + s) = a(p): compare a's window with b's, starting the search 2 px off the answer.
  const cv::Point2d s = shiftBetween(a(roi), b, {160.0 + 1.0, 100.0 + expected - 2.0}) - cv::Point2d(160, 100);
  EXPECT_NEAR(s.y, expected, 0.05) << "shift " << s;
  EXPECT_NEAR(s.x, 0.0, 0.05) << "shift " << s;
}

TEST(Renderer, GroundPointLandsAtItsProjectedPixel) {
  // A dark Gaussian spot at a known ground position: its image centroid is the projection.
  const Eigen::Vector2d spot(1.43, -0.12);
  class Spot final : public Material {
   public:
    explicit Spot(Eigen::Vector2d c) : c_(c) {}
    std::string name() const override { return "spot"; }
    double finestTexel() const override { return 0.25e-3; }
    double minHeight() const override { return 0; }
    double maxHeight() const override { return 0; }
    void fillTile(const TileRequest& q, float* a, float* h) const override {
      // 4x4 sub-samples per texel approximate the box average of a smooth spot.
      for (int j = 0; j < q.n; ++j)
        for (int i = 0; i < q.n; ++i) {
          double s = 0;
          for (int sj = 0; sj < 4; ++sj)
            for (int si = 0; si < 4; ++si) {
              const double x = q.x0 + (i + (si + 0.5) / 4) * q.texel_m - c_.x();
              const double y = q.y0 + (j + (sj + 0.5) / 4) * q.texel_m - c_.y();
              s += std::exp(-(x * x + y * y) / (2 * 0.006 * 0.006));
            }
          a[j * q.n + i] = static_cast<float>(0.8 - 0.6 * s / 16);
          h[j * q.n + i] = 0.f;
        }
    }
   private:
    Eigen::Vector2d c_;
  };
  auto scene = std::make_shared<Scene>();
  scene->ground = std::make_shared<Terrain>(std::make_shared<Spot>(spot));
  const Camera cam = monoCamera();
  Renderer r(scene, cam, monoMount());
  const cv::Mat img = r.renderRadiance(SE3d(), 0);
  const auto uv = groundToPixel(cam, monoMount(), {spot.x(), spot.y(), 0.0});
  ASSERT_TRUE(uv);
  // Darkness-weighted centroid in a window around the expected pixel.
  const double bright = (0.8) * (scene->light.ambient + scene->light.sun * scene->light.to_sun_w.normalized().z());
  double su = 0, sv = 0, sw = 0;
  for (int v = static_cast<int>(uv->y()) - 15; v <= static_cast<int>(uv->y()) + 15; ++v)
    for (int u = static_cast<int>(uv->x()) - 15; u <= static_cast<int>(uv->x()) + 15; ++u) {
      const double w = std::max(0.0, bright - static_cast<double>(img.at<float>(v, u)));
      su += w * u;
      sv += w * v;
      sw += w;
    }
  ASSERT_GT(sw, 0.0);
  EXPECT_NEAR(su / sw, uv->x(), 0.05);
  EXPECT_NEAR(sv / sw, uv->y(), 0.05);
}

TEST(Renderer, GroundHomographyAlignsConsecutiveMonoFrames) {
  // Warping frame 2 into frame 1 through the ground plane with the true motion aligns them;
  // a motion wrong by 3 mm does not.
  auto scene = analyticScene(11);
  const Camera cam = monoCamera();
  Renderer r(scene, cam, monoMount());
  const SE3d T_w_b1 = SE3d::fromYaw(0.2, {0.5, 0.3, 0.0});
  const SE3d T_b1_b2 = SE3d::fromYaw(deg2rad(0.4), {0.011, 0.001, 0.0});
  const cv::Mat i1 = r.renderRadiance(T_w_b1, 0);
  const cv::Mat i2 = r.renderRadiance(T_w_b1 * T_b1_b2, 0);
  auto residual = [&](const SE3d& motion) {
    const Eigen::Matrix3d H = normalizeHomography(groundHomography(cam.K(), monoMount(), motion));
    cv::Mat Hcv(3, 3, CV_64F);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) Hcv.at<double>(a, b) = H(a, b);
    cv::Mat warped;  // warped(p1) = i2(H p1)
    cv::warpPerspective(i2, warped, Hcv, i2.size(), cv::INTER_CUBIC | cv::WARP_INVERSE_MAP);
    const cv::Rect roi(160, 300, 320, 160);
    return shiftBetween(i1(roi), warped, {160.0, 300.0}) - cv::Point2d(160, 300);
  };
  const cv::Point2d good = residual(T_b1_b2);
  EXPECT_LT(std::hypot(good.x, good.y), 0.05) << good;
  const cv::Point2d bad = residual(T_b1_b2 * SE3d::fromYaw(0.0, {0.003, 0.0, 0.0}));
  EXPECT_GT(std::hypot(bad.x, bad.y), 0.3) << bad;
}

TEST(Renderer, ConsecutiveDownwardFramesCorrelate) {
  auto scene = analyticScene(5);
  Renderer r(scene, downCamera(), downMount());
  const cv::Mat a = r.renderRadiance(SE3d(), 0);
  const cv::Mat b = r.renderRadiance(SE3d(), 0);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);  // deterministic
  EXPECT_NEAR(nccAt(a, b), 1.0, 1e-9);
  cv::Scalar mean, sd;
  cv::meanStdDev(a, mean, sd);
  EXPECT_GT(sd[0], 0.02);  // textured
}

TEST(Renderer, RaysHitTheHeightFieldOnItsSurface) {
  auto scene = analyticScene(3, 0.08);
  const auto& mat = dynamic_cast<const AnalyticMaterial&>(scene->ground->material());
  Renderer r(scene, downCamera(), downMount());
  const Eigen::Vector3d o(0.0, 0.0, 0.453);
  int hits = 0;
  for (double a = -0.4; a <= 0.4; a += 0.05)
    for (double b = -0.3; b <= 0.3; b += 0.05) {
      const Eigen::Vector3d d = Eigen::Vector3d(a, b, -1.0).normalized();
      const RayHit h = r.castRay(o, d, 0, 1.0 / 574 / 2);
      ASSERT_EQ(h.what, RayHit::What::kGround);
      EXPECT_NEAR(h.p_w.z(), mat.heightAt(h.p_w.x(), h.p_w.y()), 2e-4);  // texel-level interpolation
      EXPECT_NEAR((h.p_w - o).normalized().dot(d), 1.0, 1e-9);
      ++hits;
    }
  EXPECT_GT(hits, 100);
}

// A trilinear lookup is the blend of two bilinear ones: of a tile's texels at the finer level
// and of their coarser partners stored beside them (Terrain::Tile), at the same fractions. The
// reference here interpolates each level by itself from the stored tile; the sampler does
// both at once, and albedos() (a pixel's points together) gives what albedo() gives point by
// point, also for points in different tiles.
TEST(Renderer, TrilinearLookupBlendsTwoBilinearLevels) {
  auto scene = analyticScene(5);
  const Terrain& terrain = *scene->ground;
  Terrain::Sampler sampler(terrain);
  const int n = terrain.options().tile_texels;
  auto reference = [&](double x, double y, const Terrain::Sampler::Lod& lod) {
    const double inv = 1.0 / (terrain.finestTexel() * std::ldexp(1.0, lod.level));
    const double gx = x * inv - 0.5, gy = y * inv - 0.5;
    const auto gi = static_cast<std::int64_t>(std::floor(gx)), gj = static_cast<std::int64_t>(std::floor(gy));
    const float ax = static_cast<float>(gx - std::floor(gx)), ay = static_cast<float>(gy - std::floor(gy));
    const auto tile = terrain.tile(lod.level, gi >= 0 ? gi / n : (gi + 1) / n - 1, gj >= 0 ? gj / n : (gj + 1) / n - 1);
    const std::int64_t i = ((gi % n) + n) % n, j = ((gj % n) + n) % n;
    auto at = [&](std::int64_t di, std::int64_t dj, int which) {
      return tile->albedo[static_cast<std::size_t>(2 * ((i + di) * (n + 1) + (j + dj)) + which)];
    };
    float v[2];
    for (int which = 0; which < 2; ++which) {
      const float top = at(0, 0, which) + ax * (at(1, 0, which) - at(0, 0, which));
      const float bot = at(0, 1, which) + ax * (at(1, 1, which) - at(0, 1, which));
      v[which] = top + ay * (bot - top);
    }
    return lod.two ? v[0] + lod.blend * (v[1] - v[0]) : v[0];
  };
  int checked = 0, two = 0;
  for (const double footprint : {2e-4, 7e-4, 1.3e-3, 5e-3, 0.021}) {
    const Terrain::Sampler::Lod lod = sampler.lodFor(footprint);
    two += lod.two ? 1 : 0;
    const double step = 3.7 * footprint;
    for (double x0 = -0.9; x0 < 0.9; x0 += 0.137)
      for (double y0 = -0.7; y0 < 0.7; y0 += 0.113) {
        // Four points a little apart, as a pixel's sub-samples, sometimes across a tile edge.
        const double xs[4] = {x0, x0 + step, x0, x0 + step}, ys[4] = {y0, y0, y0 + step, y0 + step};
        float out[4];
        sampler.albedos(xs, ys, 4, lod, out);
        for (int k = 0; k < 4; ++k) {
          const float one = sampler.albedo(xs[k], ys[k], lod);
          EXPECT_FLOAT_EQ(out[k], one) << xs[k] << " " << ys[k];
          EXPECT_NEAR(one, reference(xs[k], ys[k], lod), 1e-6) << xs[k] << " " << ys[k] << " level " << lod.level;
          ++checked;
        }
      }
  }
  EXPECT_GT(checked, 3000);
  EXPECT_GE(two, 3);  // most footprints blend two levels
}

// The march solves the crossing with each bilinear cell exactly: a hit lies on the surface
// the terrain stores (level 0 here: a footprint far below a texel), for steep rays and
// shallow ones alike.
TEST(Renderer, HitsLieExactlyOnTheStoredBilinearSurface) {
  auto scene = analyticScene(3, 0.08);
  Renderer r(scene, downCamera(), downMount());
  Terrain::Sampler sampler(*scene->ground);
  int hits = 0;
  for (const double z0 : {0.453, 0.6})
    for (double a = -1.5; a <= 1.5; a += 0.25)
      for (double b = -0.8; b <= 0.8; b += 0.2) {
        const Eigen::Vector3d o(0.1, -0.2, z0);
        const Eigen::Vector3d d = Eigen::Vector3d(a, b, -1.0).normalized();
        const RayHit h = r.castRay(o, d, 0, 1e-5);
        if (h.what != RayHit::What::kGround) continue;
        EXPECT_NEAR(h.p_w.z(), static_cast<double>(sampler.height(h.p_w.x(), h.p_w.y(), 0)), 1e-6)
            << "ray " << d.transpose();
        ++hits;
      }
  EXPECT_GT(hits, 200);
}

// The hit is the first crossing: sampled finely (a tenth of a texel) from where the ray enters
// the relief's height range, the ray stays above the stored surface until the hit, also for
// shallow rays that pass over many cells and skip blocks and tiles. The normal returned is the
// surface's there.
TEST(Renderer, HitIsTheFirstCrossingOfTheSurface) {
  auto scene = analyticScene(3, 0.08);
  Renderer r(scene, downCamera(), downMount());
  Terrain::Sampler sampler(*scene->ground);
  const double texel = scene->ground->finestTexel();
  const double hmax = scene->ground->maxHeight();
  int hits = 0, shallow = 0;
  for (const double z0 : {0.453, 0.2})
    for (double a = -4.0; a <= 4.0; a += 0.5)
      for (double b = -3.0; b <= 3.0; b += 0.75) {
        const Eigen::Vector3d o(0.05, 0.1, z0);
        const Eigen::Vector3d d = Eigen::Vector3d(a, b, -1.0).normalized();
        const RayHit h = r.castRay(o, d, 0, 1e-5);
        if (h.what != RayHit::What::kGround) continue;
        ++hits;
        if (-d.z() < 0.3) ++shallow;
        const double t_enter = std::max(0.0, (hmax - o.z()) / d.z());
        const double dt = 0.1 * texel / std::max(std::hypot(d.x(), d.y()), 1e-3);
        for (double t = t_enter; t < h.range - 1e-9; t += dt) {
          const Eigen::Vector3d p = o + t * d;
          ASSERT_GE(p.z() - static_cast<double>(sampler.height(p.x(), p.y(), 0)), -1e-7)
              << "ray " << d.transpose() << " below the surface at t = " << t << " before its hit at " << h.range;
        }
        // The normal: the height gradient, by central differences on the bilinear surface.
        const double e = 0.01 * texel;
        const Eigen::Vector3d& q = h.p_w;
        const double gx = (static_cast<double>(sampler.height(q.x() + e, q.y(), 0)) -
                           static_cast<double>(sampler.height(q.x() - e, q.y(), 0))) / (2 * e);
        const double gy = (static_cast<double>(sampler.height(q.x(), q.y() + e, 0)) -
                           static_cast<double>(sampler.height(q.x(), q.y() - e, 0))) / (2 * e);
        const Eigen::Vector3d n = Eigen::Vector3d(-gx, -gy, 1.0).normalized();
        EXPECT_GT(n.dot(h.n_w), 0.999) << "ray " << d.transpose();  // a cell edge may lie within e
      }
  EXPECT_GT(hits, 300);
  EXPECT_GT(shallow, 100);
}

TEST(Renderer, BoxesOccludeTheGroundAndShadowsDarkenIt) {
  auto scene = analyticScene(9);
  BoxObject bench;
  bench.name = "bench";
  bench.min_w = {-1.0, 0.3, 0.0};
  bench.max_w = {5.0, 1.3, 0.75};
  bench.albedo = 0.9;
  scene->boxes.push_back(bench);
  Renderer r(scene, monoCamera(), monoMount());
  // A ray from the camera towards the bench side hits the box first.
  const Eigen::Vector3d o(0.2, 0.0, 0.9);
  const RayHit h = r.castRay(o, Eigen::Vector3d(1.0, 0.6, -0.3).normalized(), 0);
  EXPECT_EQ(h.what, RayHit::What::kBox);
  EXPECT_NEAR(h.p_w.y(), 0.3, 1e-9);
  const RayHit g = r.castRay(o, Eigen::Vector3d(1.0, -0.2, -0.6).normalized(), 0);
  EXPECT_EQ(g.what, RayHit::What::kGround);
  EXPECT_NEAR(g.p_w.z(), 0.0, 1e-12);

  // The vehicle's own shadow straight under a downward camera darkens the image centre.
  auto lit = analyticScene(9);
  auto shaded = analyticScene(9);
  ShadowCaster own;
  own.frame = ShadowCaster::Frame::kBody;
  own.centre = {0.0, 0.0};
  own.half_size = {0.5, 0.5};
  own.height_m = 0.6;
  shaded->shadows.push_back(own);
  lit->light.to_sun_w = shaded->light.to_sun_w = {0.0, 0.0, 1.0};
  const double m_lit = cv::mean(Renderer(lit, downCamera(), downMount()).renderRadiance(SE3d(), 0))[0];
  const double m_shaded = cv::mean(Renderer(shaded, downCamera(), downMount()).renderRadiance(SE3d(), 0))[0];
  EXPECT_LT(m_shaded, 0.75 * m_lit);
}

TEST(Renderer, MultiThreadedFrameEqualsSingleThreaded) {
  auto scene = analyticScene(4, 0.03);
  RenderOptions one, two;
  one.supersampling = two.supersampling = 1;
  two.threads = 2;
  const SE3d pose = SE3d::fromYaw(0.3, {0.1, 0.2, 0.0});
  const cv::Mat a = Renderer(scene, monoCamera(), monoMount(), one).renderRadiance(pose, 0);
  const cv::Mat b = Renderer(scene, monoCamera(), monoMount(), two).renderRadiance(pose, 0);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(Renderer, GroundRowsWithoutBoxesEqualTheGeneralPath) {
  // A height field with no boxes is rendered by its own row loop (renderGroundRow); a box far
  // behind the camera, seen by no ray, sends the same frame through the general one (castRays
  // and shade). Both do the same operations, so the frames are equal to the bit: over relief
  // under both rigs (through the raster), under the tilted one with the raster left out (the
  // march alone, its rays by sub-sample rows), with and without shadows, and under a tilted
  // lens whose model ends inside the image (sub-samples without a ray: the row loop then sets
  // them up one by one).
  enum class Rig { kTilted, kTiltedMarch, kTiltedLensEdge, kDown };
  for (const Rig rig : {Rig::kTilted, Rig::kTiltedMarch, Rig::kTiltedLensEdge, Rig::kDown})
    for (const bool shadows : {false, true}) {
      const bool down = rig == Rig::kDown;
      const char* name = down                        ? "down"
                         : rig == Rig::kTilted       ? "tilted"
                         : rig == Rig::kTiltedMarch  ? "tilted, march"
                                                     : "tilted, lens edge";
      auto lean = down ? materialScene("soil") : analyticScene(4, 0.03);
      if (shadows) {
        ShadowCaster own;
        own.centre = {0.6, 0.1};
        own.half_size = {0.3, 0.2};
        lean->shadows.push_back(own);
      }
      auto general = std::make_shared<Scene>(*lean);
      BoxObject behind;
      behind.name = "behind";
      behind.min_w = {-30.0, -1.0, 0.0};
      behind.max_w = {-29.0, 1.0, 1.0};
      general->boxes.push_back(behind);
      RenderOptions o;
      o.supersampling = 2;
      if (rig == Rig::kTiltedMarch) o.raster.max_vertices_per_sample = 1.0;
      // The tilted rig at half its resolution (the same field of view); the downward one as it
      // is, where the raster finds most rays' cells.
      Camera cam = down ? downCamera() : monoCamera();
      if (!down) {
        cam.width /= 2;
        cam.height /= 2;
        cam.fx /= 2;
        cam.fy /= 2;
        cam.cx = 159.5;
        cam.cy = 119.5;
      }
      if (rig == Rig::kTiltedLensEdge) {
        // Barrel distortion whose radial map stops increasing at a distorted radius of 0.54,
        // inside the image's sides (0.60) and corners (0.75): no ray there.
        cam.model = DistortionModel::kRadTan;
        cam.distortion = {-0.5, 0.0, 0.0, 0.0};
      }
      const SE3d mount = down ? downMount() : monoMount();
      const SE3d pose = SE3d::fromYaw(0.2, {0.05, -0.1, 0.0});
      // Which way the ground rows find their hits: the raster, or the march alone (its rays by
      // sub-sample rows where every sub-sample has one).
      GroundRaster raster(o.raster);
      const Rays rays = raysOf(cam, o.supersampling);
      const SE3d T_ws = pose * mount;
      raster.build(*lean->ground, cam, T_ws.rotation(), T_ws.translation(), rays.dirs.data(), rays.angle.data(),
                   o.supersampling, lean->max_range_m);
      EXPECT_EQ(raster.drawn(), rig != Rig::kTiltedMarch) << name;
      const auto no_ray = std::count_if(rays.dirs.begin(), rays.dirs.end(),
                                        [](const Eigen::Vector3f& r) { return std::isnan(r.z()); });
      if (rig == Rig::kTiltedLensEdge) {
        EXPECT_GT(no_ray, static_cast<std::ptrdiff_t>(rays.dirs.size() / 20)) << name;
      } else {
        EXPECT_EQ(no_ray, 0) << name;
      }
      const cv::Mat a = Renderer(lean, cam, mount, o).renderRadiance(pose, 0);
      const cv::Mat b = Renderer(general, cam, mount, o).renderRadiance(pose, 0);
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << name << (shadows ? ", shadows" : "");
      // (The frame sees relief: not a constant image; and a corner outside the lens is black.)
      cv::Scalar mean, sd;
      cv::meanStdDev(a, mean, sd);
      EXPECT_GT(sd[0], 0.01) << name;
      if (rig == Rig::kTiltedLensEdge) {
        EXPECT_EQ(a.at<float>(a.rows - 1, 0), 0.f) << name;
      }
    }
}

TEST(Renderer, ReliefFootprintScaleTradesTheReliefsDetail) {
  // Soil under the tilted rig at half its resolution (the same field of view): 2x2
  // frames with the relief at its default level, one and two levels coarser, against 4x4
  // (whose relief is a level finer). The coarser the relief, the farther the frame lies from
  // the reference; the scale 1 is the default frame to the bit.
  auto scene = materialScene("soil");
  Camera cam = monoCamera();
  cam.width = 320;
  cam.height = 240;
  cam.fx = cam.fy = 535.0 / 2;
  cam.cx = 159.5;
  cam.cy = 119.5;
  const SE3d pose = SE3d::fromYaw(0.1, {0.03, 0.0, 0.0});
  auto frame = [&](int ss, double scale) {
    RenderOptions o;
    o.supersampling = ss;
    o.relief_footprint_scale = scale;
    return Renderer(scene, cam, monoMount(), o).renderRadiance(pose, 0);
  };
  const cv::Mat ref = frame(4, 1.0);
  const cv::Mat by_default = Renderer(scene, cam, monoMount()).renderRadiance(pose, 0);
  const cv::Mat one = frame(2, 1.0), two = frame(2, 2.0), four = frame(2, 4.0);
  EXPECT_EQ(cv::norm(one, by_default, cv::NORM_INF), 0.0);
  const double e1 = cv::norm(one, ref), e2 = cv::norm(two, ref), e4 = cv::norm(four, ref);
  EXPECT_GT(e2, 1.15 * e1);
  EXPECT_GT(e4, 1.15 * e2);
}

TEST(Renderer, RasterOptionsReachTheRaster) {
  // Soil under the tilted rig at half its resolution. Allowed 8 vertices a sub-sample, the
  // raster draws the tilted camera's levels, and the frame is the march's but for a few
  // pixels; split along one diagonal only (not on or above the surface), its cells let rays
  // through the relief and many more pixels differ: so the options reach the raster.
  auto scene = materialScene("soil");
  const Camera cam = monoCamera().scaled(320, 240);
  const SE3d pose = SE3d::fromYaw(0.1, {0.03, 0.0, 0.0});
  RenderOptions march, drawn, one_diagonal;
  march.raster_ground = false;
  drawn.raster.max_vertices_per_sample = 8.0;
  one_diagonal.raster.max_vertices_per_sample = 8.0;
  one_diagonal.raster.conservative_diagonal = false;
  const cv::Mat m = Renderer(scene, cam, monoMount(), march).renderRadiance(pose, 0);
  auto differing = [&](const RenderOptions& o) {
    cv::Mat diff;
    cv::absdiff(Renderer(scene, cam, monoMount(), o).renderRadiance(pose, 0), m, diff);
    return cv::countNonZero(diff > 1e-6);
  };
  const int with_raster = differing(drawn), with_one_diagonal = differing(one_diagonal);
  EXPECT_LE(with_raster, 8) << with_raster << " pixels differ";
  EXPECT_GT(with_one_diagonal, 10 * with_raster + 10) << with_one_diagonal << " against " << with_raster;
}

TEST(Renderer, AFrameDoesNotDependOnTheFramesBefore) {
  // The raster's buffers are kept per thread, from frame to frame and from one renderer to the
  // next: a frame rendered again, after frames at other poses and another rig's frame (another
  // size), is the same to the bit.
  auto scene = materialScene("soil");
  const Camera cam = monoCamera().scaled(320, 240);
  const Renderer tilted(scene, cam, monoMount());
  const Renderer down(scene, downCamera(), downMount());
  const SE3d pose = SE3d::fromYaw(0.1, {0.03, 0.0, 0.0});
  const cv::Mat first = tilted.renderRadiance(pose, 0);
  (void)tilted.renderRadiance(SE3d::fromYaw(2.0, {0.4, -0.3, 0.0}), 0);
  (void)down.renderRadiance(SE3d::fromYaw(-0.5, {0.1, 0.2, 0.0}), 0);
  (void)tilted.renderRadiance(SE3d::fromYaw(-1.2, {-0.2, 0.5, 0.0}), 0);
  const cv::Mat again = tilted.renderRadiance(pose, 0);
  EXPECT_EQ(cv::norm(first, again, cv::NORM_INF), 0.0);
}

TEST(Renderer, InvalidInputsAreRejected) {
  auto scene = analyticScene(1);
  Camera bad = monoCamera();
  bad.fx = -1;
  EXPECT_THROW(Renderer(scene, bad, monoMount()), InvalidArgument);
  RenderOptions o;
  o.supersampling = 0;
  EXPECT_THROW(Renderer(scene, monoCamera(), monoMount(), o), InvalidArgument);
  for (const double scale : {0.0, -1.0, 1.0 / 32, 17.0, std::numeric_limits<double>::quiet_NaN()}) {
    RenderOptions r;
    r.relief_footprint_scale = scale;
    EXPECT_THROW(Renderer(scene, monoCamera(), monoMount(), r), InvalidArgument) << scale;
  }
  for (const double v : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    RenderOptions r;
    r.raster.max_vertices_per_sample = v;
    EXPECT_THROW(Renderer(scene, monoCamera(), monoMount(), r), InvalidArgument) << v;
  }
  for (const double f : {-0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    RenderOptions r, l;
    r.raster.min_fraction = f;
    l.raster.min_fraction_long = f;
    EXPECT_THROW(Renderer(scene, monoCamera(), monoMount(), r), InvalidArgument) << f;
    EXPECT_THROW(Renderer(scene, monoCamera(), monoMount(), l), InvalidArgument) << f;
  }
  for (const double c : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    RenderOptions r;
    r.raster.long_march_cells = c;
    EXPECT_THROW(Renderer(scene, monoCamera(), monoMount(), r), InvalidArgument) << c;
  }
  for (const double b : {0.0, std::numeric_limits<double>::quiet_NaN()}) {
    RenderOptions r;
    r.raster.max_box_samples_per_sample = b;
    EXPECT_THROW(Renderer(scene, monoCamera(), monoMount(), r), InvalidArgument) << b;
  }
  RenderOptions lanes;
  lanes.raster.widest_lanes = 4;
  EXPECT_THROW(Renderer(scene, monoCamera(), monoMount(), lanes), InvalidArgument);
}

}  // namespace agrivo::sim::test
