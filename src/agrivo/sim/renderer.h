#pragma once
// Ray-casting renderer of a Scene for a calibrated camera (any model of camera/) mounted on
// the vehicle at T_BS. Renders one frame for any body pose on demand: the closed-loop API.
//
// Per pixel, ss x ss sub-samples on a regular grid inside the pixel's square (pixel centre
// convention of docs/conventions.md: pixel (u, v) covers [u-0.5, u+0.5] x [v-0.5, v+0.5]),
// each a ray from the optical centre through the distorted sub-pixel position, intersected
// with the terrain and the boxes; the texture is sampled with a footprint matched to the
// sub-sample's size on the surface (mip-mapping). The pixel value is the mean radiance.

#include <opencv2/core.hpp>
#include <memory>
#include <vector>

#include "agrivo/camera/camera.h"
#include "agrivo/geometry/se3.h"
#include "agrivo/sim/ground_raster.h"
#include "agrivo/sim/scene.h"

namespace agrivo::sim {

struct RenderOptions {
  int supersampling = 2;        ///< sub-samples per pixel along each axis (2: 2x2 = 4)
  int threads = 1;              ///< threads for one frame (rows split between them)
  /// Over a height field, find the cell each sub-sample sees by rasterizing the cells
  /// (GroundRaster: the march's hits, much faster) and march only the rays it leaves;
  /// false: march every ray (Terrain::Sampler::firstHits).
  bool raster_ground = true;
  /// March the rays of a pixel's sub-samples four at a time, in vector lanes, where the CPU
  /// can (Terrain::Sampler::setPacketMarch: the same crossings); false: one by one.
  bool packet_march = true;
  /// The widest lanes of that march: 8 (eight rays at a time where the CPU has AVX-512,
  /// otherwise four; Terrain::Sampler::setPacketLanes) or 4. The same images either way.
  int packet_lanes = 8;
  /// The footprint angle the march and the raster's hits take the relief's level from, times this
  /// (the raster picks the levels it draws by the unscaled one: where they differ, rays go to the
  /// march):
  /// 1 (default) takes the level whose texels are 0.5-1 sub-sample footprints wide; 2 takes
  /// the relief one level coarser (faster, and coarser geometry: seen by seed 000's tilted
  /// camera, soil took 0.64 of its time with 1.5 times the error against a 4x4 reference,
  /// build/bin/render_quality; docs/simulator_speed_log.md), 0.5 one level finer. The texture's
  /// filtering keeps the sub-sample's own footprint. In [1/16, 16].
  double relief_footprint_scale = 1.0;
  /// How the raster draws (GroundRasterOptions' defaults). Its max_vertices_per_sample
  /// decides which levels it draws: 8 (default) the tilted camera's levels too; 1 only those
  /// whose cells are larger than the sub-samples (the downward rig's), so the tilted camera's
  /// rays are marched (the same images but for a few pixels: docs/simulator.md).
  /// max_vertices_per_sample > 0, min_fraction and min_fraction_long in [0, 1],
  /// long_march_cells >= 0, max_box_samples_per_sample > 0, widest_lanes 8 or 16.
  GroundRasterOptions raster;
  bool Check(std::string* why) const;
};

/// What a ray hit (for tests and the ground-truth tools).
struct RayHit {
  enum class What { kNothing, kGround, kBox };
  What what = What::kNothing;
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();  ///< hit point (m)
  double range = 0.0;                             ///< distance from the optical centre (m)
  int box = -1;                                   ///< index of the box hit
  /// Ground hits: the unit normal of the surface hit (world, z up).
  Eigen::Vector3d n_w = Eigen::Vector3d::UnitZ();
};

class Renderer {
 public:
  /// Most sub-samples a frame (width * height * supersampling^2) a Renderer takes: it keeps a
  /// ray of 12 bytes for each, so this bounds that table at 768 MiB (e.g. 4096 x 4096 px at 2x2).
  static constexpr double kMaxSubSamples = 67108864.0;  // 2^26
  /// Whether a frame of the camera at this super-sampling is within kMaxSubSamples; if not,
  /// why (for the constructor and for checks made before any renderer is built).
  static bool frameFits(const Camera& camera, int supersampling, std::string* why = nullptr);

  /// Throws InvalidArgument for an invalid camera or options, or a frame of more than
  /// kMaxSubSamples sub-samples.
  Renderer(std::shared_ptr<const Scene> scene, Camera camera, SE3d T_BS, RenderOptions options = {});

  const Camera& camera() const { return camera_; }
  const SE3d& T_BS() const { return T_BS_; }
  const RenderOptions& options() const { return options_; }
  const Scene& scene() const { return *scene_; }
  /// The unit ray of each sub-sample in the camera frame, in the order (v, u, sy, sx) (z NaN:
  /// outside the lens model), and the angle one sub-sample subtends at each pixel (rad): what
  /// the frames' rays and footprints are made from (for tools and tests).
  const std::vector<Eigen::Vector3f>& subSampleRays() const { return rays_s_; }
  const std::vector<float>& subSampleAngles() const { return pixel_angle_; }

  /// Linear radiance image (CV_32FC1, camera size) for the body at T_w_b at time t_ns
  /// (t_ns moves boxes and shadows that move). Call Terrain::beginEpoch() between frames
  /// to bound the tile cache (renderSequence-style callers do).
  cv::Mat renderRadiance(const SE3d& T_w_b, TimeNs t_ns) const;

  /// Mean of renderRadiance over several poses (motion blur over a shutter time).
  cv::Mat renderRadianceBlurred(const std::vector<SE3d>& T_w_b, const std::vector<TimeNs>& t_ns) const;

  /// Casts one ray (world frame, d unit) against the scene at time t_ns.
  RayHit castRay(const Eigen::Vector3d& o_w, const Eigen::Vector3d& d_w, TimeNs t_ns,
                 double pixel_angle = 0.0) const;

 private:
  RayHit castRay(const Eigen::Vector3d& o_w, const Eigen::Vector3d& d_w, TimeNs t_ns,
                 double pixel_angle, Terrain::Sampler& sampler) const;
  /// Casts n rays from o together (their height-field marches interleaved): the same hits as
  /// n calls of castRay. With a raster, ray k is sub-sample samples[k] of its frame: its
  /// ground hit is the raster's where it has one (the rest are marched).
  void castRays(const Eigen::Vector3d& o, const Eigen::Vector3d* d_w, const double* pixel_angle, int n,
                TimeNs t_ns, Terrain::Sampler& sampler, RayHit* hits, const GroundRaster* raster = nullptr,
                const std::size_t* samples = nullptr) const;
  /// The ground part of castRays: the first crossing of ray k (from o, direction dirs[k],
  /// over [0, t1s[k]); t1s[k] <= 0: none) with the height field, footprint angle
  /// footprint_angles[k]: the raster's where it found one, the rest marched.
  void groundHits(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, const double* footprint_angles,
                  const double* t1s, int n, Terrain::Sampler& sampler, const GroundRaster* raster,
                  const std::size_t* samples, Terrain::Sampler::SurfaceHit* g) const;
  void renderRows(const SE3d& T_w_b, TimeNs t_ns, int row0, int row1, cv::Mat& out,
                  const GroundRaster* raster) const;
  /// A height field and no boxes: the image row v, its rays cast and shaded as castRays and
  /// renderRows's shade do it (the same operations, so the same image), without the general
  /// hit records between them.
  /// unshadowed: sun_visibility is 1 everywhere (no shadow casters).
  template <class SunVisibility>
  void renderGroundRow(const Eigen::Matrix3d& R, const Eigen::Vector3d& o, int v, Terrain::Sampler& sampler,
                       const GroundRaster* raster, const SunVisibility& sun_visibility, bool unshadowed,
                       float* dst) const;
  /// Flat ground and no boxes: the image row v, lit by irradiance(x, y), which is
  /// constant_irradiance everywhere where that is >= 0; left: scratch for width columns.
  template <class Irradiance>
  void renderFlatRow(const Eigen::Matrix3d& R, const Eigen::Vector3d& o, int v, Terrain::Sampler& sampler,
                     const Irradiance& irradiance, double constant_irradiance, int* left, float* dst) const;

  std::shared_ptr<const Scene> scene_;
  Camera camera_;
  SE3d T_BS_;
  RenderOptions options_;
  // Unit rays in the camera frame for each sub-sample, row-major over (v, u, sy, sx);
  // invalid rays (outside the model's domain) have z = NaN.
  std::vector<Eigen::Vector3f> rays_s_;
  std::vector<float> pixel_angle_;  ///< angle subtended by one sub-sample (rad), per pixel
  bool all_rays_valid_ = true;      ///< no sub-sample lies outside the lens model's domain
};

}  // namespace agrivo::sim
