#include "agrivo/sim/ground_raster.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <type_traits>

#include "agrivo/sim/bilinear_root.h"
#include "agrivo/sim/raster_cells.h"

namespace agrivo::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kMargin = 4;      // cells around what the sparse rays see
constexpr std::int64_t kMaxSide = 1 << 15;  // vertices along a grid's side (a cell is (i << 16) | j)

struct Box {
  double xmin = kInf, xmax = -kInf, ymin = kInf, ymax = -kInf;
  long samples = 0;
  double cells = 0.0;  // the relief's cells its rays would march through, summed
  void add(double x, double y) {
    xmin = std::min(xmin, x);
    xmax = std::max(xmax, x);
    ymin = std::min(ymin, y);
    ymax = std::max(ymax, y);
  }
};

}  // namespace

void GroundRaster::build(const Terrain& terrain, const Camera& camera, const Eigen::Matrix3d& R_ws,
                         const Eigen::Vector3d& o_w, const Eigen::Vector3f* rays, const float* pixel_angle, int ss,
                         double max_range, double footprint_scale) {
  const int W = camera.width, H = camera.height, nss = ss * ss;
  const std::size_t count = static_cast<std::size_t>(W) * H * nss;
  grids_.clear();
  nearest_.clear();
  o_ = o_w;
  max_h_ = terrain.maxHeight();
  inv_texel0_ = 1.0 / terrain.finestTexel();
  min_h_ = terrain.minHeight();
  level_h_ = terrain.levelHeight();
  if (terrain.isFlat()) return;
  // Each ray crosses the relief at one level (Terrain::oneLevelPerRay), so each sub-sample
  // takes the cells of its own ray's level only; from lower down, where the march's level
  // goes coarser along a ray, every ray is marched.
  if (!terrain.oneLevelPerRay(o_w.z())) return;
  const int levels = terrain.options().levels;  // (at most 24: a grid index fits level_'s bytes)

  // 1. What each level's rays can see: the points where they enter and leave the height
  // range. From every kSparse-th sub-sample along each image axis and those on the image's
  // edges: a grid too small leaves a ray near its edge without a cell, and the ray is marched.
  constexpr int kSparse = 4;
  Terrain::Sampler sampler(terrain);
  std::vector<Box> boxes(static_cast<std::size_t>(levels));
  const double oz = o_w.z();
  const int W2 = W * ss, H2 = H * ss;
  for (int y = 0; y < H2; y = y + kSparse < H2 || y == H2 - 1 ? y + kSparse : H2 - 1)
    for (int x = 0; x < W2; x = x + kSparse < W2 || x == W2 - 1 ? x + kSparse : W2 - 1) {
      const std::size_t k = static_cast<std::size_t>((y / ss) * W + x / ss) * static_cast<std::size_t>(nss) +
                            static_cast<std::size_t>((y % ss) * ss + x % ss);
      const Eigen::Vector3f& r = rays[k];
      if (std::isnan(r.z())) continue;
      // As Renderer::renderRows and castRays compute them.
      const Eigen::Vector3d d = R_ws * r.cast<double>();
      if (!(d.z() < -1e-12)) continue;
      const double fa = static_cast<double>(pixel_angle[k / static_cast<std::size_t>(nss)]) /
                        std::sqrt(std::max(-d.z(), 1e-3)) * footprint_scale;
      const double inv_dz = 1.0 / d.z();
      const double t_top = std::max(0.0, (max_h_ - oz) * inv_dz);
      const double t_bot = std::min(max_range, (min_h_ - oz) * inv_dz);
      if (!(t_top < t_bot)) continue;
      // The ray's level (the march's: its footprint at the relief's middle height).
      const int l = static_cast<int>(sampler.levelFor((level_h_ - oz) * inv_dz * fa));
      Box& b = boxes[static_cast<std::size_t>(l)];
      b.samples += kSparse * kSparse;
      // (Its path through the relief's height range, in the level's texels.)
      b.cells += (t_bot - t_top) * std::sqrt(d.x() * d.x() + d.y() * d.y()) * inv_texel0_ /
                 static_cast<double>(std::int64_t{1} << l);
      b.add(o_w.x() + t_top * d.x(), o_w.y() + t_top * d.y());
      b.add(o_w.x() + t_bot * d.x(), o_w.y() + t_bot * d.y());
    }

  // 2. Each level's vertex grid: heights from the tiles, projected.
  const int n = terrain.options().tile_texels;
  const int stride = n + 1;
  int shift = 0;
  while ((1 << shift) < n) ++shift;
  const std::int64_t mask = n - 1;
  std::size_t total = 0;
  for (int l = 0; l < levels; ++l) {
    const Box& b = boxes[static_cast<std::size_t>(l)];
    if (b.samples == 0) continue;
    // Few rays ask for it: left to the march, unless marching them would be long.
    const double per_ray = b.cells * (kSparse * kSparse) / static_cast<double>(b.samples);
    const double min_fraction = per_ray > options_.long_march_cells ? options_.min_fraction_long : options_.min_fraction;
    if (static_cast<double>(b.samples) < min_fraction * static_cast<double>(count)) continue;
    Grid g;
    g.level = l;
    g.texel = terrain.finestTexel() * std::ldexp(1.0, l);
    g.inv_texel = 1.0 / g.texel;
    // Cell (i, j) spans vertices i .. i + 1 (grid coordinate x / texel - 0.5), kMargin cells of margin.
    g.i0 = static_cast<std::int64_t>(std::floor(b.xmin * g.inv_texel - 0.5)) - kMargin;
    g.j0 = static_cast<std::int64_t>(std::floor(b.ymin * g.inv_texel - 0.5)) - kMargin;
    const auto i1 = static_cast<std::int64_t>(std::floor(b.xmax * g.inv_texel - 0.5)) + kMargin + 1;
    const auto j1 = static_cast<std::int64_t>(std::floor(b.ymax * g.inv_texel - 0.5)) + kMargin + 1;
    // (Whether it holds too many vertices for its sub-samples is decided from those in view,
    // below.)
    const double vertices = static_cast<double>(i1 - g.i0 + 1) * static_cast<double>(j1 - g.j0 + 1);
    if (static_cast<double>(total) + vertices > 1e9 || i1 - g.i0 + 1 > kMaxSide || j1 - g.j0 + 1 > kMaxSide) continue;
    g.r_lo = l == 0 ? -kInf : std::ldexp(1.0, l);
    g.r_hi = l + 1 >= terrain.options().levels ? kInf : std::ldexp(1.0, l + 1);
    g.gx = o_w.x() * g.inv_texel - 0.5 - static_cast<double>(g.i0);
    g.gy = o_w.y() * g.inv_texel - 0.5 - static_cast<double>(g.j0);
    g.samples = static_cast<double>(b.samples);
    g.ni = static_cast<int>(i1 - g.i0 + 1);
    g.nj = static_cast<int>(j1 - g.j0 + 1);
    g.base = total;
    total += static_cast<std::size_t>(g.ni) * static_cast<std::size_t>(g.nj);
    grids_.push_back(g);
  }
  if (grids_.empty()) return;
  heights_.resize(total);
  pu_.resize(total);
  pv_.resize(total);
  pw_.resize(total);
  const Eigen::Matrix3d R_sw = R_ws.transpose();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const bool pinhole = camera.model == DistortionModel::kNone;
  // Vertices eight at a time and cells sixteen at a time where the CPU can (the same values).
  const bool sixteen = sixteenLanes();
  // Whether the box of vertices [ia, ib) x [ja, jb) (texel indices), heights [z0, z1], may be
  // seen: its corners' projections (a corner behind the camera or outside the lens model
  // counts as seen) span a box that meets the image, with a margin for the lens's curvature.
  auto boxInView = [&](std::int64_t ia, std::int64_t ib, std::int64_t ja, std::int64_t jb, double texel, double z0,
                       double z1) {
    double lo_u = kInf, hi_u = -kInf, lo_v = kInf, hi_v = -kInf;
    for (const std::int64_t i : {ia, ib})
      for (const std::int64_t j : {ja, jb})
        for (const double z : {z0, z1}) {
          const Eigen::Vector3d p_c =
              R_sw * (Eigen::Vector3d((static_cast<double>(i) + 0.5) * texel, (static_cast<double>(j) + 0.5) * texel, z) - o_w);
          Eigen::Vector2d uv;
          if (!camera.project(p_c, &uv)) return true;
          lo_u = std::min(lo_u, uv.x());
          hi_u = std::max(hi_u, uv.x());
          lo_v = std::min(lo_v, uv.y());
          hi_v = std::max(hi_v, uv.y());
        }
    const double margin = 0.05 * (W + H);
    return hi_u >= -margin && lo_u <= W + margin && hi_v >= -margin && lo_v <= H + margin;
  };
  // The vertices of a grid's tiles whose box (the tile's square, from the terrain's lowest
  // point to its highest) may be seen: a bounding box of the ground a level is asked for holds
  // many others under a tilted camera, more where it looks along neither axis.
  auto verticesInView = [&](const Grid& g) {
    double sum = 0.0;
    for (std::int64_t ti = g.i0 >> shift; ti <= (g.i0 + g.ni - 1) >> shift; ++ti)
      for (std::int64_t tj = g.j0 >> shift; tj <= (g.j0 + g.nj - 1) >> shift; ++tj) {
        const std::int64_t ia = std::max(g.i0, ti << shift), ib = std::min(g.i0 + g.ni, (ti + 1) << shift);
        const std::int64_t ja = std::max(g.j0, tj << shift), jb = std::min(g.j0 + g.nj, (tj + 1) << shift);
        if (boxInView(ia, ib, ja, jb, g.texel, min_h_, max_h_)) sum += static_cast<double>((ib - ia) * (jb - ja));
      }
    return sum;
  };
  // A grid's vertex rows: those boxSamples reads (pass 0), or the others (pass 1).
  auto project = [&](const Grid& g, int pass) {
    auto inPass = [&](std::int64_t i) {
      const std::int64_t r = (i - g.i0) % kCostStride;
      return (r == kCostStride / 2 || r == kCostStride / 2 + 1) == (pass == 0);
    };
    // Tile by tile: each tile's part of the grid read from it, unless the tile's box (its
    // square, from the terrain's lowest point to the tile's highest) projects outside the
    // image (a bounding box of the grid holds many such tiles under a tilted camera).
    for (std::int64_t ti = g.i0 >> shift; ti <= (g.i0 + g.ni - 1) >> shift; ++ti)
      for (std::int64_t tj = g.j0 >> shift; tj <= (g.j0 + g.nj - 1) >> shift; ++tj) {
        const std::int64_t ia = std::max(g.i0, ti << shift), ib = std::min(g.i0 + g.ni, (ti + 1) << shift);
        const std::int64_t ja = std::max(g.j0, tj << shift), jb = std::min(g.j0 + g.nj, (tj + 1) << shift);
        auto clear = [&] {
          for (std::int64_t i = ia; i < ib; ++i)
            for (std::int64_t j = ja; inPass(i) && j < jb; ++j)
              pu_[g.base + static_cast<std::size_t>(i - g.i0) * static_cast<std::size_t>(g.nj) +
                  static_cast<std::size_t>(j - g.j0)] = nan;
        };
        if (!boxInView(ia, ib, ja, jb, g.texel, min_h_, max_h_)) {
          clear();
          continue;
        }
        const auto tile = terrain.tile(g.level, ti, tj);
        if (!boxInView(ia, ib, ja, jb, g.texel, min_h_, static_cast<double>(tile->max_height))) {
          clear();
          continue;
        }
        for (std::int64_t i = ia; i < ib; ++i) {
          if (!inPass(i)) continue;
          const float* col = tile->height.data() + static_cast<std::size_t>(i & mask) * static_cast<std::size_t>(stride);
          // The vertex in the camera frame: R_sw (p - o), linear in x, y and the height.
          const Eigen::Vector3d p_i = R_sw.col(0) * ((static_cast<double>(i) + 0.5) * g.texel) - R_sw * o_w;
          std::size_t q = g.base + static_cast<std::size_t>(i - g.i0) * static_cast<std::size_t>(g.nj) +
                          static_cast<std::size_t>(ja - g.j0);
          if (pinhole && sixteen) {
            // Eight at a time, the same values ([ja, jb) lies in one tile: its heights are consecutive).
            const Eigen::Vector3d c1 = R_sw.col(1), c2 = R_sw.col(2);
            projectRun(col + (ja & mask), static_cast<int>(jb - ja), static_cast<double>(ja), g.texel, p_i.data(),
                       c1.data(), c2.data(), camera.fx, camera.fy, camera.cx, camera.cy, ss, heights_.data() + q,
                       pu_.data() + q, pv_.data() + q, pw_.data() + q);
            continue;
          }
          for (std::int64_t j = ja; j < jb; ++j, ++q) {
            const float h = col[j & mask];
            heights_[q] = h;
            const Eigen::Vector3d p_c =
                p_i + R_sw.col(1) * ((static_cast<double>(j) + 0.5) * g.texel) + R_sw.col(2) * static_cast<double>(h);
            if (!(p_c.z() > 0.0)) {
              pu_[q] = nan;
              continue;
            }
            const double iz = 1.0 / p_c.z();
            Eigen::Vector2d uv;
            if (pinhole) {
              uv = Eigen::Vector2d(camera.fx * (p_c.x() * iz) + camera.cx, camera.fy * (p_c.y() * iz) + camera.cy);
            } else if (!camera.project(p_c, &uv)) {
              pu_[q] = nan;
              continue;
            }
            // Sub-sample coordinates: sub-sample (X, Y) lies at pixel ((X + 0.5) / ss - 0.5, ...).
            pu_[q] = static_cast<float>((uv.x() + 0.5) * ss - 0.5);
            pv_[q] = static_cast<float>((uv.y() + 0.5) * ss - 0.5);
            pw_[q] = static_cast<float>(iz);
          }
        }
      }
  };
  // Each grid's rows that estimate its drawing's cost first: a grid whose cells overlap many
  // times over is left to the march (its rays find no cell of their own level), and its other
  // vertices are not projected. So are the coarser grids after it (grids_ go from fine to
  // coarse): their levels average the same spikes (blades of grass) into a smooth surface,
  // which the march crosses in a few steps, so drawing them does not pay either. The grids
  // drawn are those before the first left.
  // A grid with more vertices in view than options.max_vertices_per_sample for each
  // sub-sample asking for it is left to the march too, but not the grids after it.
  std::size_t kept = 0;
  for (const Grid& g : grids_) {
    if (!(verticesInView(g) <= options_.max_vertices_per_sample * g.samples)) continue;
    project(g, 0);
    if (boxSamples(g, W2, H2) > options_.max_box_samples_per_sample * g.samples) break;
    project(g, 1);
    grids_[kept++] = g;
  }
  grids_.resize(kept);
  if (grids_.empty()) return;  // (nearest_ is empty: no sub-sample has a cell)
  setSampleGrids(terrain, R_ws, rays, pixel_angle, W, ss, count, footprint_scale);

  // 3. The cells, two triangles each, into the sub-samples of their level (nearest wins). A
  // depth of 0 is no cell (1 / depth is positive in front of the camera).
  // (Emptied above: every sub-sample's {0, 0}, a trivial type's zero fill.)
  static_assert(std::is_trivial_v<NearestCell>);
  nearest_.resize(count);
  std::vector<std::size_t> col_index(static_cast<std::size_t>(W2)), row_index(static_cast<std::size_t>(H2));
  for (int x = 0; x < W2; ++x)
    col_index[static_cast<std::size_t>(x)] = static_cast<std::size_t>((x / ss) * nss + x % ss);
  for (int y = 0; y < H2; ++y)
    row_index[static_cast<std::size_t>(y)] = static_cast<std::size_t>((y / ss) * W) * nss + static_cast<std::size_t>((y % ss) * ss);
  for (std::size_t gi = 0; gi < grids_.size(); ++gi) {
    const Grid& g = grids_[gi];
    const auto slot = static_cast<std::uint8_t>(gi);
    const auto nj = static_cast<std::size_t>(g.nj);
    // Cell (ai, aj)'s set-up into *out; false: it covers no sub-sample.
    auto setUp = [&](int ai, int aj, CellSetup* out) {
      // The cell's corners a (i, j), b (i + 1, j), c (i + 1, j + 1), d (i, j + 1), split along
      // the diagonal that puts both triangles on or above the bilinear surface: with the twist
      // k = h_a - h_b - h_d + h_c, the surface minus triangles abc, acd is -k w (1 - u) and
      // -k u (1 - w) (u, w: the position in the cell), minus abd, bcd it is k u w and
      // k (1 - u) (1 - w). So a ray meets a cell's triangles before its surface (see hit()).
      const std::size_t q00 = g.base + static_cast<std::size_t>(ai) * nj + static_cast<std::size_t>(aj);
      const bool along_ac = !options_.conservative_diagonal || (static_cast<double>(heights_[q00]) - static_cast<double>(heights_[q00 + nj])) -
                                (static_cast<double>(heights_[q00 + 1]) - static_cast<double>(heights_[q00 + nj + 1])) >= 0.0;
      // Triangles (p, q, r) and (p, r, s) in the order a b c d (along ac) or b c d a (along bd).
      const std::size_t qp = along_ac ? q00 : q00 + nj, qq = along_ac ? q00 + nj : q00 + nj + 1;
      const std::size_t qr = along_ac ? q00 + nj + 1 : q00 + 1, qs = along_ac ? q00 + 1 : q00;
      const float ax = pu_[qp], ay = pv_[qp], bx = pu_[qq], by = pv_[qq];
      const float cx = pu_[qr], cy = pv_[qr], dx = pu_[qs], dy = pv_[qs];
      const float lo_x = std::min(std::min(ax, bx), std::min(cx, dx)), hi_x = std::max(std::max(ax, bx), std::max(cx, dx));
      const float lo_y = std::min(std::min(ay, by), std::min(cy, dy)), hi_y = std::max(std::max(ay, by), std::max(cy, dy));
      // (Also false for a corner that did not project: NaN.)
      // (Only the rows of this level's sub-samples.)
      const auto first_y = static_cast<float>(g.y_first), last_y = static_cast<float>(g.y_end - 1);
      if (!(hi_x >= 0.f && lo_x <= static_cast<float>(W2 - 1) && hi_y >= first_y && lo_y <= last_y)) return false;
      const float area1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
      const float area2 = (cx - ax) * (dy - ay) - (cy - ay) * (dx - ax);
      // A triangle is drawn where it faces the camera (with options.cull_back_faces), its
      // corners then going round clockwise in the image (y down): the camera lies above its
      // plane. The ray's first meeting with the triangles (a height field over the bilinear
      // one) is where it goes below them: a triangle facing it. So only the triangles behind
      // that one are left out, and the nearest drawn is the same.
      const bool ok1 = options_.cull_back_faces ? area1 < -1e-12f : std::fabs(area1) > 1e-12f;
      const bool ok2 = options_.cull_back_faces ? area2 < -1e-12f : std::fabs(area2) > 1e-12f;
      if (!ok1 && !ok2) return false;
      const float i1 = ok1 ? 1.f / area1 : 0.f, i2 = ok2 ? 1.f / area2 : 0.f;
      // The samples (at integer coordinates) the weights below may accept: a point whose
      // weights are all >= kRasterEdge lies at most 2 |kRasterEdge| of the triangle's extent outside
      // its box, so the box widened by a little more than that holds every one of them.
      const float pad_x = 1e-3f * (1.f + (hi_x - lo_x)), pad_y = 1e-3f * (1.f + (hi_y - lo_y));
      // (Clamped to the image before the conversions, which then truncate non-negative
      // values: the floor, and the ceiling by one comparison; std::floor and std::ceil are
      // calls without SSE4.1.)
      const float lx = std::max(0.f, lo_x - pad_x), ly = std::max(first_y, lo_y - pad_y);
      const int x0 = static_cast<int>(lx) + (static_cast<float>(static_cast<int>(lx)) < lx ? 1 : 0);
      const int y0 = static_cast<int>(ly) + (static_cast<float>(static_cast<int>(ly)) < ly ? 1 : 0);
      const int x1 = static_cast<int>(std::min(hi_x + pad_x, static_cast<float>(W2 - 1)));
      const int y1 = static_cast<int>(std::min(hi_y + pad_y, last_y));
      if (x0 > x1 || y0 > y1) return false;
      CellSetup& cs = *out;
      cs.x0 = x0;
      cs.x1 = x1;
      cs.y0 = y0;
      cs.y1 = y1;
      cs.wa = pw_[qp];
      cs.wb = pw_[qq];
      cs.wc = pw_[qr];
      cs.wd = pw_[qs];
      cs.id = static_cast<std::int32_t>((ai << 16) | aj);
      // Barycentric weights, linear in the sample position: of p and q in pqr (the rest is
      // r's), of p and s in prs (the rest is r's); their steps along x ...
      // (A degenerate triangle has weights of -1 and steps of 0: no sample is in it.)
      cs.s1a = (by - cy) * i1;
      cs.s1b = (cy - ay) * i1;
      cs.s2a = (cy - dy) * i2;
      cs.s2d = (ay - cy) * i2;
      // ... and along y; at the first column, first row.
      cs.t1a = (cx - bx) * i1;
      cs.t1b = (ax - cx) * i1;
      cs.t2a = (dx - cx) * i2;
      cs.t2d = (cx - ax) * i2;
      const auto fx = static_cast<float>(x0), fy0 = static_cast<float>(y0);
      cs.r1a = ok1 ? ((bx - fx) * (cy - fy0) - (by - fy0) * (cx - fx)) * i1 : -1.f;
      cs.r1b = ok1 ? ((cx - fx) * (ay - fy0) - (cy - fy0) * (ax - fx)) * i1 : -1.f;
      cs.r2a = ok2 ? ((cx - fx) * (dy - fy0) - (cy - fy0) * (dx - fx)) * i2 : -1.f;
      cs.r2d = ok2 ? ((ax - fx) * (cy - fy0) - (ay - fy0) * (cx - fx)) * i2 : -1.f;
      return true;
    };
    // Row by row, in order (the nearest cell wins; of two as near, the first drawn): eight
    // cells' set-ups at a time where the CPU can (setUpCells), the rest one by one.
    const bool eight = options_.packets && Terrain::Sampler::packetMarchAvailable();
    const std::uint8_t* levels_drawn = level_.data();
    CellSetup cs[8];
    for (int ai = 0; ai + 1 < g.ni; ++ai)
      for (int aj = 0; aj + 1 < g.nj;) {
        if (sixteen && aj + 16 < g.nj) {
          drawCells16(g, ai, aj, W2, row_index.data(), col_index.data(), levels_drawn, slot);
          aj += 16;
          continue;
        }
        if (eight && aj + 8 < g.nj) {
          const unsigned drawn = setUpCells(g, ai, aj, W2, cs);
          for (int l = 0; l < 8; ++l)
            if (drawn >> l & 1u) drawCell(cs[l], row_index.data(), col_index.data(), nearest_.data(), levels_drawn, slot);
          aj += 8;
          continue;
        }
        if (setUp(ai, aj, &cs[0]))
          drawCell(cs[0], row_index.data(), col_index.data(), nearest_.data(), levels_drawn, slot);
        ++aj;
      }
  }
}

void GroundRaster::setSampleGrids(const Terrain& terrain, const Eigen::Matrix3d& R_ws, const Eigen::Vector3f* rays,
                                  const float* pixel_angle, int W, int ss, std::size_t count,
                                  double footprint_scale) {
  const int nss = ss * ss;
  const int H = static_cast<int>(count / (static_cast<std::size_t>(W) * static_cast<std::size_t>(nss)));
  SampleLevels in;
  std::fill(std::begin(in.grid_of_level), std::end(in.grid_of_level), kNoGrid);
  for (std::size_t gi = 0; gi < grids_.size(); ++gi) in.grid_of_level[grids_[gi].level] = static_cast<std::uint8_t>(gi);
  level_.resize(count);
  // The level is levelFor(t fa) = floor(log2 r), r = t fa / texel0, 0 where r <= 1 and at most
  // the coarsest: with t = (o.z - level_h) / -d.z (the relief's middle) and fa = angle /
  // sqrt(max(-d.z, 1e-3)), r^2 = c^2 angle^2 / (d.z^2 max(-d.z, 1e-3)), c = (o.z - level_h)
  // scale / texel0, and floor(log2 r) = floor(floor(log2 r^2) / 2): half the exponent of r^2.
  // In floats (a sub-sample within their rounding of a level's edge may take the next level's
  // grid: hit() checks the ray's level in doubles and leaves such a ray to the march).
  in.c = static_cast<float>((o_.z() - level_h_) * footprint_scale * inv_texel0_);
  in.r20 = static_cast<float>(R_ws(2, 0));
  in.r21 = static_cast<float>(R_ws(2, 1));
  in.r22 = static_cast<float>(R_ws(2, 2));
  in.last = std::min(terrain.options().levels - 1, 31);  // (grid_of_level's size; levels are at most 24)
  // Per pixel row, the lowest and highest level of its sub-samples that descend.
  row_levels_.resize(static_cast<std::size_t>(H));
  // Per pixel row, the grid all its sub-samples take (kNoGrid: none, or several).
  row_grid_.resize(static_cast<std::size_t>(H));
  const float* r = rays[0].data();
  const std::size_t per_row = static_cast<std::size_t>(W) * static_cast<std::size_t>(nss);
  const bool sixteen = sixteenLanes() && nss == 4 &&
                       per_row % 16 == 0;
  for (int v = 0; v < H; ++v) {
    const std::size_t k0 = static_cast<std::size_t>(v) * per_row;
    int lo = 1 << 30, hi = -1;
    if (sixteen) {
      sampleLevels16(in, r + 3 * k0, pixel_angle + static_cast<std::size_t>(v) * W, per_row, level_.data() + k0, &lo,
                     &hi);
    } else {
      for (std::size_t i = 0; i < per_row; ++i) {
        const std::size_t k = k0 + i;
        const float ca = in.c * pixel_angle[k / static_cast<std::size_t>(nss)];
        const float down = -(in.r20 * r[3 * k] + in.r21 * r[3 * k + 1] + in.r22 * r[3 * k + 2]);
        const float q = ca * ca / (down * down * std::max(down, 1e-3f));
        std::uint32_t bits;
        std::memcpy(&bits, &q, sizeof bits);
        const int e = static_cast<int>(bits >> 23) - 127;  // (q >= 0; q = inf: 128)
        const int l = std::clamp(e >> 1, 0, in.last);
        // (A ray that does not descend, or outside the lens model (NaN), has none.)
        const bool descends = down > 1e-12f;
        level_[k] = descends ? in.grid_of_level[l] : kNoGrid;
        if (descends) {
          lo = std::min(lo, l);
          hi = std::max(hi, l);
        }
      }
    }
    row_levels_[static_cast<std::size_t>(v)] = {lo, hi};
    // Whether every sub-sample of the row takes one grid (read while the row is in the cache).
    const std::uint8_t* row = level_.data() + k0;
    const std::uint8_t first = row[0];
    std::uint8_t differ = 0;  // (in bytes: the loop goes to vector operations)
    for (std::size_t i = 0; i < per_row; ++i) differ = static_cast<std::uint8_t>(differ | (row[i] ^ first));
    row_grid_[static_cast<std::size_t>(v)] = differ == 0 ? first : kNoGrid;
  }
  // Each grid's sub-sample rows: those of the pixel rows whose levels span its level.
  for (std::size_t gi = 0; gi < grids_.size(); ++gi) {
    Grid& g = grids_[gi];
    // (Its longest run of rows that are its own.)
    int best_first = 0, best_end = 0;
    for (int v = 0; v < H;) {
      if (row_grid_[static_cast<std::size_t>(v)] != gi) {
        ++v;
        continue;
      }
      int end = v;
      while (end < H && row_grid_[static_cast<std::size_t>(end)] == gi) ++end;
      if (end - v > best_end - best_first) {
        best_first = v;
        best_end = end;
      }
      v = end;
    }
    g.pure_first = best_first * ss;
    g.pure_end = best_end * ss;
    int first = H, end = 0;
    for (int v = 0; v < H; ++v)
      if (row_levels_[static_cast<std::size_t>(v)].first <= g.level &&
          g.level <= row_levels_[static_cast<std::size_t>(v)].second) {
        first = std::min(first, v);
        end = v + 1;
      }
    g.y_first = first < end ? first * ss : 0;
    g.y_end = first < end ? end * ss : 0;
  }
}

double GroundRaster::boxSamples(const Grid& g, int W2, int H2) const {
  const auto nj = static_cast<std::size_t>(g.nj);
  const float last_x = static_cast<float>(W2 - 1), last_y = static_cast<float>(H2 - 1);
  const bool sixteen = sixteenLanes();
  double sum = 0.0;  // (0 in a grid of fewer than kCostStride / 2 + 2 vertex rows: drawn)
  for (int ai = kCostStride / 2; ai + 1 < g.ni; ai += kCostStride) {
    const std::size_t q0 = g.base + static_cast<std::size_t>(ai) * nj;
    const float* u = pu_.data() + q0;
    const float* v = pv_.data() + q0;
    float part[kBoxLanes] = {};
    const std::size_t cells = nj - 1;
    const std::size_t first = sixteen ? static_cast<std::size_t>(boxRowSum16(u, v, nj, last_x, last_y, part)) : 0;
    for (std::size_t j = first; j < cells; ++j) {
      // A corner behind the camera (u NaN; its v is not set) counts nothing.
      const float any_nan = u[j] + u[j + 1] + u[j + nj] + u[j + nj + 1];
      if (!(any_nan == any_nan)) continue;
      const float lo_x = std::min(std::min(u[j], u[j + 1]), std::min(u[j + nj], u[j + nj + 1]));
      const float hi_x = std::max(std::max(u[j], u[j + 1]), std::max(u[j + nj], u[j + nj + 1]));
      const float lo_y = std::min(std::min(v[j], v[j + 1]), std::min(v[j + nj], v[j + nj + 1]));
      const float hi_y = std::max(std::max(v[j], v[j + 1]), std::max(v[j + nj], v[j + nj + 1]));
      // (Boxes outside the image count nothing.)
      const float w = std::min(hi_x, last_x) - std::max(lo_x, 0.f) + 1.f;
      const float h = std::min(hi_y, last_y) - std::max(lo_y, 0.f) + 1.f;
      if (w > 0.f && h > 0.f) part[j % kBoxLanes] += w * h;
    }
    float row_sum = 0.f;
    for (float p : part) row_sum += p;
    sum += static_cast<double>(row_sum);
  }
  return sum * kCostStride;
}

bool GroundRaster::sameCells(const GroundRaster& other) const {
  if (nearest_.size() != other.nearest_.size() || grids_.size() != other.grids_.size()) return false;
  for (std::size_t k = 0; k < nearest_.size(); ++k) {
    if (nearest_[k].w != other.nearest_[k].w) return false;
    if (!(nearest_[k].w > 0.f)) continue;
    if (nearest_[k].id != other.nearest_[k].id || (grids_.size() > 1 && level_[k] != other.level_[k])) return false;
  }
  return true;
}

std::size_t GroundRaster::covered() const {
  return static_cast<std::size_t>(
      std::count_if(nearest_.begin(), nearest_.end(), [](const NearestCell& c) { return c.w > 0.f; }));
}

bool GroundRaster::hit(std::size_t k, const Eigen::Vector3d& d, double footprint_angle, double t_end,
                       Terrain::Sampler::SurfaceHit* out) const {
  if (!hitOne(k, d, footprint_angle, out)) return false;
  // The march, up to t_end, would find this crossing, or none beyond t_end.
  if (!(out->t < t_end)) *out = Terrain::Sampler::SurfaceHit();
  return true;
}

int GroundRaster::hits(const std::size_t* samples, const Eigen::Vector3d* dirs, const double* footprint_angles,
                       const double* t_ends, int count, Terrain::Sampler::SurfaceHit* out, int* left) const {
  if (sixteenLanes())
    return hitPackets8(samples, dirs, footprint_angles, t_ends, count, out, left);
  if (options_.packets && Terrain::Sampler::packetMarchAvailable())
    return hitPackets(samples, dirs, footprint_angles, t_ends, count, out, left);
  return hitEach(samples, dirs, footprint_angles, t_ends, count, out, left);
}

int GroundRaster::hitEach(const std::size_t* samples, const Eigen::Vector3d* dirs, const double* footprint_angles,
                          const double* t_ends, int count, Terrain::Sampler::SurfaceHit* out, int* left) const {
  int n_left = 0;
  for (int k = 0; k < count; ++k) {
    if (!(t_ends[k] > 0.0)) {
      out[k] = Terrain::Sampler::SurfaceHit();
    } else if (!hit(samples[k], dirs[k], footprint_angles[k], t_ends[k], &out[k])) {
      left[n_left++] = k;
    }
  }
  return n_left;
}

inline bool GroundRaster::hitOne(std::size_t k, const Eigen::Vector3d& d, double footprint_angle,
                                 Terrain::Sampler::SurfaceHit* out) const {
  if (!hasCell(k)) return false;
  const std::int32_t id = nearest_[k].id;
  const Grid& g = grids_[level_[k]];
  std::int64_t ai = id >> 16, aj = id & 0xFFFF;
  const double oz = o_.z(), dz = d.z();
  const double inv_dz = 1.0 / dz;
  const double t_top = std::max(0.0, (max_h_ - oz) * inv_dz);
  const double t_bot = (min_h_ - oz) * inv_dz;
  // The march crosses this ray's relief at the level its footprint asks for where the ray
  // crosses its middle height, all through it (Terrain::oneLevelPerRay; Sampler::levelFor(f)
  // is L exactly where f / finestTexel() lies in [2^L, 2^(L+1)), the finest level below, the
  // coarsest above, as g.r_lo, g.r_hi hold). The sub-sample took the cells of that level's
  // grid, as build() found it in floats: checked here in doubles.
  const double r_level = (level_h_ - oz) * inv_dz * footprint_angle * inv_texel0_;
  if (!(r_level >= g.r_lo) || !(r_level < g.r_hi)) return false;
  const double du = d.x() * g.inv_texel, dw = d.y() * g.inv_texel;
  // The ray in the grid's coordinates (vertex (i0, j0) at 0): g(t) = (gx + t du, gy + t dw).
  const double gx = g.gx, gy = g.gy;
  // The ray's relief up to the cell found lies in the grid, whose cells alone were drawn,
  // where it enters the relief within it (the grid is convex). A ray near the edge of the
  // ground its level's sparse rays saw (build(), step 1) may enter outside, and cross a cell
  // there that was not drawn: march it.
  const double enter_u = gx + t_top * du, enter_w = gy + t_top * dw;
  if (!(enter_u >= 0.0 && enter_w >= 0.0 && enter_u <= static_cast<double>(g.ni - 1) &&
        enter_w <= static_cast<double>(g.nj - 1)))
    return false;
  // Where the ray enters and leaves the cell's column along each axis (a 2D DDA, walked
  // forward below).
  const int sx = du > 0.0 ? 1 : -1, sy = dw > 0.0 ? 1 : -1;
  double enter_x = -kInf, exit_x = kInf, step_x = kInf, enter_y = -kInf, exit_y = kInf, step_y = kInf;
  if (du != 0.0) {
    const double inv = 1.0 / du;
    step_x = std::fabs(inv);
    enter_x = (static_cast<double>(ai + (sx > 0 ? 0 : 1)) - gx) * inv;
    exit_x = enter_x + step_x;
  }
  if (dw != 0.0) {
    const double inv = 1.0 / dw;
    step_y = std::fabs(inv);
    enter_y = (static_cast<double>(aj + (sy > 0 ? 0 : 1)) - gy) * inv;
    exit_y = enter_y + step_y;
  }
  const double ta = std::max(t_top, std::max(enter_x, enter_y));
  const double tb = std::min(t_bot, std::min(exit_x, exit_y));
  if (!(ta < tb)) return false;
  const float* h = heights_.data();
  const auto nj = static_cast<std::size_t>(g.nj);
  // The crossing in cell (ci, cj) over [t0, t1]: tau after t0 (-1: none, 0: it enters below).
  double e10 = 0.0, e01 = 0.0, kk = 0.0, ua = 0.0, wa = 0.0;
  auto cross = [&](std::int64_t ci, std::int64_t cj, double t0, double t1) {
    const float* c = h + g.base + static_cast<std::size_t>(ci) * nj + static_cast<std::size_t>(cj);
    const float h00 = c[0], h10 = c[nj], h01 = c[1], h11 = c[nj + 1];
    if (oz + t1 * dz > static_cast<double>(std::max(std::max(h00, h10), std::max(h01, h11)))) return -2.0;
    const auto v00 = static_cast<double>(h00), v10 = static_cast<double>(h10);
    const auto v01 = static_cast<double>(h01), v11 = static_cast<double>(h11);
    ua = gx + t0 * du - static_cast<double>(ci);
    wa = gy + t0 * dw - static_cast<double>(cj);
    e10 = v10 - v00;
    e01 = v01 - v00;
    kk = v00 - v10 - v01 + v11;
    const double f0 = oz + t0 * dz - (v00 + e10 * ua + e01 * wa + kk * ua * wa);
    if (f0 <= 0.0) return 0.0;
    const double f1 = dz - (e10 + kk * wa) * du - (e01 + kk * ua) * dw;
    const double f2 = -kk * du * dw;
    return firstBilinearRoot(f0, f1, f2, t1 - t0);
  };
  // The ray meets the triangles of the cell found before any other cell's and before its
  // surface, which lies on or below them (build()): its first crossing is in this cell or in
  // one it enters after it. Walked forward (a 2D DDA) over at most kForward cells.
  double t_in = ta, t_out = tb, tau = -1.0;
  std::int64_t fi = ai, fj = aj;
  double fx_exit = exit_x, fy_exit = exit_y;
  for (int step = 0;; ++step) {
    tau = cross(fi, fj, t_in, t_out);
    if (tau >= 0.0) break;
    if (step + 1 >= kForward || !(t_out < t_bot)) return false;
    if (fx_exit <= fy_exit) {
      fi += sx;
      fx_exit += step_x;
    } else {
      fj += sy;
      fy_exit += step_y;
    }
    if (fi < 0 || fj < 0 || fi + 1 >= g.ni || fj + 1 >= g.nj) return false;  // off the grid: march it
    t_in = t_out;
    t_out = std::min(t_bot, std::min(fx_exit, fy_exit));
    if (!(t_in < t_out)) return false;
  }
  // Entering a cell below its surface: the ray crossed it before (the raster's rounding).
  if (tau == 0.0 && t_in > t_top) return false;
  out->t = t_in + tau;
  out->dzdx = (e10 + kk * (wa + tau * dw)) * g.inv_texel;
  out->dzdy = (e01 + kk * (ua + tau * du)) * g.inv_texel;
  return true;
}

}  // namespace agrivo::sim
