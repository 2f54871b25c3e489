#pragma once
// GroundRaster: which bilinear cell of a height field each sub-sample of a frame sees, found
// by rasterizing the cells instead of marching every ray (Terrain::Sampler::firstHits), and
// the ray's exact crossing with that cell's surface.
//
// For one frame (camera pose, the renderer's sub-sample rays), from a camera at least the
// relief's depth above it (Terrain::oneLevelPerRay; from lower down nothing is drawn and every
// ray is marched):
//  1. Which mip levels to draw, and where: the march crosses each ray's relief at one level,
//     its footprint's at the relief's middle height. From a sparse subset of the rays, the
//     ground each level's rays see (from where they enter the terrain's height range to where
//     they leave it) is boxed. A level is drawn unless few sub-samples ask for it
//     (options.min_fraction, min_fraction_long), or its grid holds more than
//     options.max_vertices_per_sample vertices in view for each sub-sample asking for it.
//  2. Its grid vertices over that box are projected with the camera model (tiles whose box
//     falls outside the image are skipped); every sub-sample's level is found (in floats); and
//     each bilinear cell is drawn as two triangles (those facing the camera) into the
//     sub-samples of its own level with a depth test (on 1 / depth, interpolated affinely in
//     the image), over the rows holding them, unless the boxes of its cells would hold many
//     times the sub-samples asking for it (options.max_box_samples_per_sample: blades of grass
//     seen from the side, which the march crosses more cheaply). Each cell is split along the diagonal that keeps both triangles on
//     or above its bilinear surface, so a ray meets some cell's triangles before it meets any
//     surface: the triangles drawn in front at a sub-sample belong to the first cell of its
//     level whose triangles the ray meets, and the ray's first crossing lies in that cell or in
//     one after it.
//  3. hit(): the ray's first crossing, walking forward from that cell over the cells it
//     crosses (the same quadratic per cell as the march), where the ray's level (checked in
//     doubles) is the cell's. A ray with no cell, another level, an entry into the relief
//     outside its grid, no crossing within a few cells, or one that enters a cell below its
//     surface (rounding) is left to the march.
// On x86-64 CPUs with AVX2, step 2's cells are set up eight at a time and step 3's rays taken
// four at a time, in the lanes of vector operations doing the one-by-one operations in their
// order (ground_raster_packets.cpp); with AVX-512, the cells sixteen at a time, the vertices
// and the rays eight at a time (ground_raster_cells16.cpp): the same cells and hits
// (GroundRasterOptions::packets).
// The hits are the march's: on the downward rig over soil, sugar beet, grass, weeds and
// gravel, 0-2 sub-samples in 300,000 differ (tests/sim_render/test_ground_raster.cpp), and
// no pixel of a frame by 1e-6 (docs/simulator.md, "Visibility by rasterization").

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

struct CellSetup;  // raster_cells.h

/// A sub-sample's nearest cell drawn (GroundRaster::build): its 1 / depth (0: none yet) and its
/// id, (i << 16) | j in its level's grid, side by side, so that a depth test reads one cache
/// line for both.
struct NearestCell {
  float w;  // (no initializers: a trivial type, which resize() zero-fills in one pass)
  std::int32_t id;
};

struct GroundRasterOptions {
  /// Split each cell along the diagonal that keeps its two triangles on or above its bilinear
  /// surface (what makes the first crossing lie in the cell found or after it); false: always
  /// along (i, j)-(i+1, j+1), for comparison.
  bool conservative_diagonal = true;
  /// Leave out the triangles that face away from the camera (the far flanks of clods and
  /// leaves). The ray's first meeting with the cells' triangles, which lie on or above the
  /// bilinear surface, is where it passes below them, on a triangle facing the camera: the
  /// nearest triangle drawn at a sub-sample is the same either way, but for rounding at the
  /// triangles' shared edges (a ray then entering a cell below its surface, or finding none,
  /// is marched). Under seed 000's tilted camera this drops a third of the large cells over
  /// sugar beet (docs/simulator_speed_log.md); false: every triangle, for comparison.
  bool cull_back_faces = true;
  /// A level whose vertex grid has more than this many vertices in view (in tiles whose box
  /// projects into the image) per sub-sample seeing it is left to the march. Under the
  /// downward rig a level's cells are larger than the
  /// sub-samples (under one vertex a sub-sample); a tilted camera uses each level at its own
  /// footprint over a receding ground, about 3 vertices a sub-sample (seed 000's rig). With
  /// the cells of up to 2 x 2 sub-samples drawn in vector lanes, drawing them pays there too
  /// (docs/simulator_speed_log.md); 1 leaves the tilted camera to the march.
  double max_vertices_per_sample = 8.0;
  /// A level seen by fewer than this fraction of the frame's sub-samples is left to the
  /// march: drawing one has a cost per frame besides its cells (its buffers, every ray's
  /// lookup), which a few rays do not repay. But see min_fraction_long.
  double min_fraction = 0.05;
  /// The fraction below which a level is left to the march where marching each of its rays
  /// through the relief's height range would cross more than long_march_cells of its cells
  /// on average (estimated from step 1's sparse rays): there the march costs many times what
  /// drawing does. Seed 000's far field over sugar beet (its 86 mm of leaves): 27-45 cells at
  /// levels 5-7, each asked for by 1.4-4 % of the sub-samples; over soil 8-13, sand 3-5,
  /// gravel 2-3, where drawing those levels too took longer than marching them
  /// (docs/simulator_speed_log.md).
  double min_fraction_long = 0.01;
  /// The mean march through a level's relief, in its cells, above which min_fraction_long
  /// applies instead of min_fraction.
  double long_march_cells = 20.0;
  /// A level whose cells' boxes in the image hold more sub-samples than this for each
  /// sub-sample asking for the level (estimated from every 8th row of cells) is left to the
  /// march: its cells overlap many times over, and drawing them all costs more than marching
  /// to the first. So are the coarser levels after it. Seed 000's tilted camera: 8-21 over
  /// soil, sugar beet, gravel, sand and weeds, 35-86 over grass's three finest levels; seed
  /// 001's downward camera: 2.8-2.9 over soil and sugar beet, 25 over grass
  /// (docs/simulator_speed_log.md).
  double max_box_samples_per_sample = 24.0;
  /// hits() takes four rays at a time, and build() sets up eight cells at a time, in the lanes
  /// of vector operations, where the CPU can (Terrain::Sampler::packetMarchAvailable): the same
  /// operations as one by one, lane by lane, so the same cells and hits; false: one by one (for
  /// comparison).
  bool packets = true;
  /// With packets, the widest lanes: 16, the cells sixteen at a time and the rays eight at a
  /// time where the CPU has AVX-512 (otherwise as 8); 8, the cells eight and the rays four at a
  /// time (AVX2). The same cells and hits either way.
  int widest_lanes = 16;
};

class GroundRaster {
 public:
  /// level_'s value for a sub-sample whose ray's level is not drawn.
  static constexpr std::uint8_t kNoGrid = 0xFF;
  /// Cells hit() walks forward from the one the raster found, at most.
  static constexpr int kForward = 16;
  /// Cells the packets (hitLanes) walk in their lanes: a ray whose crossing is not in the cell
  /// found is finished one by one (hit(), from that cell: the same hit), so that a group of rays
  /// does not walk on for one ray's sake. Nearly every ray crosses the cell found, but under the
  /// tilted camera's far field a tenth of the groups held a ray that walked all kForward cells.
  static constexpr int kLaneSteps = 1;

  explicit GroundRaster(GroundRasterOptions options = {}) : options_(options) {}
  /// For the next build() (the Renderer keeps one raster per thread and passes its options).
  void setOptions(const GroundRasterOptions& options) { options_ = options; }
  const GroundRasterOptions& options() const { return options_; }

  /// The visibility of one frame. rays[k] (camera frame, unit; z = NaN: none) is sub-sample
  /// k = (v * width + u) * ss^2 + sy * ss + sx of pixel (u, v) (the Renderer's order), seen
  /// from o_w with R_ws (world from camera); pixel_angle[v * width + u] is the angle of one
  /// sub-sample; max_range bounds the rays. A flat terrain has no cells: every ray is marched.
  void build(const Terrain& terrain, const Camera& camera, const Eigen::Matrix3d& R_ws, const Eigen::Vector3d& o_w,
             const Eigen::Vector3f* rays, const float* pixel_angle, int ss, double max_range,
             double footprint_scale = 1.0);

  /// The first crossing of sub-sample k's ray (from o_w, direction d_w = R_ws rays[k] in
  /// double) with the height field, where the raster found its cell and the ray's footprint
  /// angle (as firstHits takes it) asks for the cell's level where the ray enters the relief's
  /// range and at the crossing; a crossing at or beyond t_end is none (out->t = -1), as the
  /// march's up to t_end; false: march the ray.
  bool hit(std::size_t k, const Eigen::Vector3d& d_w, double footprint_angle, double t_end,
           Terrain::Sampler::SurfaceHit* out) const;

  /// hit() for the rays of a packet (ray k: sub-sample samples[k], direction dirs[k], footprint
  /// angle footprint_angles[k], up to t_ends[k]; a range that is empty (t_ends[k] <= 0) has
  /// no crossing): out[k] is the march's crossing over [0, t_ends[k]) for every ray but those
  /// left to the march, whose indices go to left[]; returns how many those are.
  int hits(const std::size_t* samples, const Eigen::Vector3d* dirs, const double* footprint_angles,
           const double* t_ends, int count, Terrain::Sampler::SurfaceHit* out, int* left) const;

  /// Sub-samples whose cell the last build() found (for tests and benchmarks).
  std::size_t covered() const;
  /// Whether the last build() drew any level (else hit() is false for every ray).
  bool drawn() const { return !grids_.empty(); }
  /// How many levels the last build() drew (for tests).
  std::size_t levelsDrawn() const { return grids_.size(); }
  /// A level the last build() drew: its vertex grid, the sub-samples step 1 found asking for
  /// it, and the sub-sample rows its cells were drawn over (build/bin/raster_stats).
  struct LevelDrawn {
    int level = 0;
    int vertices_x = 0, vertices_y = 0;
    double samples = 0.0;
    int y_first = 0, y_end = 0;
  };
  LevelDrawn levelDrawn(std::size_t i) const {
    const Grid& g = grids_.at(i);
    return {g.level, g.ni, g.nj, g.samples, g.y_first, g.y_end};
  }
  /// Whether build() found a cell for sub-sample k (hit() may still leave it to the march).
  bool hasCell(std::size_t k) const { return k < nearest_.size() && nearest_[k].w > 0.f; }
  /// Whether another build found the same cell, at the same depth, for every sub-sample (for
  /// tests).
  bool sameCells(const GroundRaster& other) const;

 private:
  struct Grid {
    int level = 0;
    double texel = 0.0, inv_texel = 0.0;
    std::int64_t i0 = 0, j0 = 0;  // first vertex (texel index at the level)
    int ni = 0, nj = 0;           // vertices along x and y
    std::size_t base = 0;         // first vertex in heights_
    double gx = 0.0, gy = 0.0;    // the camera centre in the grid's coordinates (vertex (i0, j0) at 0)
    double r_lo = 0.0, r_hi = 0.0;  // footprints / finest texel asking for this level: [r_lo, r_hi)
    double samples = 0.0;           // sub-samples asking for it (step 1's estimate)
    int y_first = 0, y_end = 0;     // the sub-sample rows [y_first, y_end) holding those, within
                                    // the frame (setSampleGrids): its cells are drawn there only
    int pure_first = 0, pure_end = 0;  // the longest run of sub-sample rows whose every sub-sample
                                       // is this grid's (setSampleGrids): drawCells16 reads no
                                       // level there
  };
  /// What setSampleGrids finds each sub-sample's level from: c, the camera's height above the
  /// relief's middle times the footprint's scale over the finest texel; the world z row of
  /// R_ws; the coarsest level; and the grid drawn at each level (kNoGrid: none).
  struct SampleLevels {
    float c = 0.f, r20 = 0.f, r21 = 0.f, r22 = 0.f;
    int last = 0;
    std::uint8_t grid_of_level[32];
  };
  /// setSampleGrids' operations for `count` (a multiple of 16) consecutive sub-samples of one
  /// pixel row, 2 x 2 a pixel (rays: their x, y, z; pixel_angle: their pixels'), sixteen at a
  /// time (ground_raster_cells16.cpp, where sixteenLanesAvailable): their grids into out, and
  /// the lowest and highest level of those that descend into *lo, *hi (kept where none does).
  static void sampleLevels16(const SampleLevels& in, const float* rays, const float* pixel_angle, std::size_t count,
                             std::uint8_t* out, int* lo, int* hi);
  /// level_ for every sub-sample, and each grid's rows (build(), once grids_ are chosen).
  void setSampleGrids(const Terrain& terrain, const Eigen::Matrix3d& R_ws, const Eigen::Vector3f* rays,
                      const float* pixel_angle, int W, int ss, std::size_t count, double footprint_scale);
  /// Every kCostStride-th row of a grid's cells estimates what drawing them costs.
  static constexpr int kCostStride = 8;
  /// Sub-samples the boxes of grid g's cells hold in the image, estimated from the cells of
  /// rows kCostStride / 2, 3 kCostStride / 2, ... (build(), before drawing). Each row's cells
  /// j are summed in kBoxLanes partial sums (j mod kBoxLanes, in j's order), then those in
  /// order, one by one or sixteen at a time (boxRowSum16): the same estimate either way.
  double boxSamples(const Grid& g, int W2, int H2) const;
  static constexpr int kBoxLanes = 16;
  /// The partial sums of boxSamples for one row's nj - 1 cells, sixteen at a time (x86-64 with
  /// AVX-512, ground_raster_cells16.cpp): the first multiple of 16 of them added into part;
  /// returns how many.
  static int boxRowSum16(const float* u, const float* v, std::size_t nj, float last_x, float last_y, float* part);
  /// hits() one ray at a time.
  int hitEach(const std::size_t* samples, const Eigen::Vector3d* dirs, const double* footprint_angles,
              const double* t_ends, int count, Terrain::Sampler::SurfaceHit* out, int* left) const;
  /// hits() four rays at a time (ground_raster_packets.cpp; x86-64 with AVX2, elsewhere hitEach).
  int hitPackets(const std::size_t* samples, const Eigen::Vector3d* dirs, const double* footprint_angles,
                 const double* t_ends, int count, Terrain::Sampler::SurfaceHit* out, int* left) const;
  /// hits() eight rays at a time (ground_raster_cells16.cpp; x86-64 with AVX-512, where
  /// sixteenLanesAvailable): the same hits.
  int hitPackets8(const std::size_t* samples, const Eigen::Vector3d* dirs, const double* footprint_angles,
                  const double* t_ends, int count, Terrain::Sampler::SurfaceHit* out, int* left) const;
  /// The lanes' hits for L = 4 or 8 (ground_raster_hits_lanes.h).
  template <int L>
  int hitLanes(const std::size_t* samples, const Eigen::Vector3d* dirs, const double* footprint_angles,
               const double* t_ends, int count, Terrain::Sampler::SurfaceHit* out, int* left) const;
  /// The set-ups of the eight cells (ai, aj .. aj + 7) of grid g, all inside it, for drawing
  /// into a frame W2 sub-samples wide, over the grid's rows g.y_first .. g.y_end - 1 (build(),
  /// step 3; ground_raster_packets.cpp, x86-64 with AVX2): bit l of the result says whether cell
  /// aj + l covers a sub-sample, and out[l] is then its set-up, the same as build()'s one by one.
  unsigned setUpCells(const Grid& g, int ai, int aj, int W2, CellSetup* out) const;
  /// Whether drawCells16 and projectRun can run here (x86-64 with AVX-512 F, DQ and VL).
  static bool sixteenLanesAvailable();
  /// Whether this raster takes them: packets on, at their widest, where the CPU can.
  bool sixteenLanes() const { return options_.packets && options_.widest_lanes == 16 && sixteenLanesAvailable(); }
  /// Draws cells (ai, aj .. aj + 15) of grid g, all inside it, into a frame W2 sub-samples
  /// wide, over the grid's rows (ground_raster_cells16.cpp): the same cells, depths and order
  /// as setUp and drawCell one by one.
  void drawCells16(const Grid& g, int ai, int aj, int W2, const std::size_t* row_index,
                   const std::size_t* col_index, const std::uint8_t* levels, std::uint8_t slot);
  /// build()'s projection of `count` vertices of one grid column with a pinhole camera, eight
  /// at a time: vertex j (texel index j0 + j along y) of height heights[j]; p_i, col1, col2 the
  /// column's camera-frame terms (build()); the same values as build() one by one into h_out,
  /// u_out, v_out, w_out (u NaN behind the camera).
  static void projectRun(const float* heights, int count, double j0, double texel, const double* p_i,
                         const double* col1, const double* col2, double fx, double fy, double cx, double cy,
                         int ss, float* h_out, float* u_out, float* v_out, float* w_out);
  [[gnu::always_inline]] inline bool hitOne(std::size_t k, const Eigen::Vector3d& d_w, double footprint_angle,
                                            Terrain::Sampler::SurfaceHit* out) const;

  GroundRasterOptions options_;
  std::vector<Grid> grids_;
  std::vector<float> heights_;        // every grid's vertex heights, x-major (i * nj + j)
  std::vector<float> pu_, pv_, pw_;   // projected vertices: sub-sample coordinates, 1 / depth
  std::vector<NearestCell> nearest_;  // per sub-sample: 1 / depth of the nearest cell drawn (0:
                                      // none; empty: no grid drawn) and that cell, (i << 16) | j
                                      // in its level's grid
  std::vector<std::pair<int, int>> row_levels_;  // per pixel row, its sub-samples' lowest and
                                                 // highest level (setSampleGrids)
  std::vector<std::uint8_t> row_grid_;  // per pixel row, the grid all its sub-samples take, or
                                       // kNoGrid (setSampleGrids)
  std::vector<std::uint8_t> level_;   // per sub-sample: the grid in grids_ of its ray's level
                                      // (kNoGrid: none drawn), whose cells alone it takes
  Eigen::Vector3d o_ = Eigen::Vector3d::Zero();
  double max_h_ = 0.0, min_h_ = 0.0, level_h_ = 0.0, inv_texel0_ = 1.0;
};

}  // namespace agrivo::sim
