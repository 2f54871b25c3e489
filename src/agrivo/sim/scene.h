#pragma once
// What the simulated camera looks at: a terrain (albedo over a height field), off-plane boxes
// (greenhouse benches, moving objects), flat occluders that cast shadows (the vehicle's own
// shadow, a cloud or a person), and the light. All in the world frame, metres, z up.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "agrivo/core/time.h"
#include "agrivo/geometry/se3.h"
#include "agrivo/sim/terrain.h"

namespace agrivo::sim {

/// Directional sun plus ambient light; radiance = albedo * irradiance (Lambertian).
struct Light {
  Eigen::Vector3d to_sun_w{0.35, 0.25, 1.0};  ///< direction towards the sun (normalised on use)
  double sun = 0.75;      ///< irradiance from the sun on a surface facing it (relative units)
  double ambient = 0.35;  ///< irradiance from the sky, same on every surface
  double sky = 1.2;       ///< radiance of the sky seen directly (rays that hit nothing)
};

/// An axis-aligned box standing on or above the ground (a bench, a plant pot, a moving
/// object). Its faces take their albedo from a material sampled in face coordinates.
struct BoxObject {
  std::string name;                       ///< for messages ("bench_left")
  Eigen::Vector3d min_w = Eigen::Vector3d::Zero();  ///< lower corner at t_ref (m)
  Eigen::Vector3d max_w = Eigen::Vector3d::Zero();  ///< upper corner at t_ref (m)
  Eigen::Vector3d velocity_w = Eigen::Vector3d::Zero();  ///< motion of the box (m/s)
  TimeNs t_ref_ns = 0;                    ///< time at which the box is at min_w..max_w
  std::shared_ptr<Terrain> texture;       ///< albedo of the faces (height unused); null: albedo
  double albedo = 0.5;                    ///< albedo when texture is null, scale otherwise
};

/// A flat occluder parallel to the ground that casts a shadow: a rectangle at a height,
/// attached to the vehicle (its own shadow) or moving in the world (a passing shadow).
struct ShadowCaster {
  enum class Frame { kBody, kWorld };
  Frame frame = Frame::kBody;        ///< rectangle defined in the body frame or the world
  Eigen::Vector2d centre{0.0, 0.0};  ///< rectangle centre (m) in its frame at t_ref
  Eigen::Vector2d half_size{0.4, 0.2};  ///< half extents along its x and y (m)
  double yaw = 0.0;                  ///< rotation of the rectangle in its frame (rad)
  double height_m = 0.6;             ///< height of the occluder above z = 0 (m)
  Eigen::Vector2d velocity{0.0, 0.0};  ///< motion in its frame (m/s), world casters
  TimeNs t_ref_ns = 0;               ///< reference time of centre
  double transmittance = 0.25;       ///< sun light let through (0 black shadow, 1 none)
  double penumbra_m = 0.02;          ///< width of the soft shadow edge on the ground (m)
};

struct Scene {
  std::shared_ptr<Terrain> ground;    ///< required
  std::vector<BoxObject> boxes;
  std::vector<ShadowCaster> shadows;
  Light light;
  double max_range_m = 40.0;          ///< rays longer than this see the sky
};

}  // namespace agrivo::sim
