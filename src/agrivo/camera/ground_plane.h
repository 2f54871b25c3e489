#pragma once
// The ground as a plane in the body (vehicle) frame, and the maps between pixels and ground
// points it induces.
//
// Frames (docs/conventions.md):
//   B (body / vehicle, REP-103): origin on the ground under the turning centre, x forward,
//     y left, z up.
//   S (camera / sensor, OpenCV): x right, y down, z along the optical axis.
//   T_BS is the pose of the camera in the body frame: p_B = T_BS * p_S.
//   T_b1_b2 is the pose of the body at time 2 in the body frame at time 1 (vehicle motion):
//     p_b1 = T_b1_b2 * p_b2. The same camera at both times: c1 = S at b1, c2 = S at b2.
//   Pixels (u, v) = (column, row), centre of the top-left pixel at (0, 0). Units SI (m, rad).

#include <Eigen/Core>
#include <optional>

#include "agrivo/camera/camera.h"
#include "agrivo/geometry/se3.h"

namespace agrivo {

/// A plane in the body frame: the points p_B with n_B . p_B = d. n_B is a unit vector and, for
/// ground, points up (towards the cameras), so a camera above the ground has
/// n_B . t_BS - d > 0 (its height over the plane). Default: the plane z = 0.
struct GroundPlane {
  Eigen::Vector3d n_B = Eigen::Vector3d::UnitZ();  ///< unit normal, body frame
  double d = 0.0;  ///< offset (m): signed distance of the plane from the body origin along n_B

  GroundPlane() = default;
  /// Plane normal . p_B = offset; normalised (n_B = normal / |normal|, d = offset / |normal|).
  /// Throws InvalidArgument when normal is zero or a value is not finite.
  GroundPlane(const Eigen::Vector3d& normal_B, double offset);

  /// The horizontal plane z = z0 (e.g. z0 = -0.05: ground 5 cm below the body origin).
  static GroundPlane atHeight(double z0);
  /// A tilted plane through (0, 0, z0): its normal is the body z axis rotated by
  /// Ry(pitch) * Rx(roll), n_B = (sin(pitch) cos(roll), -sin(roll), cos(pitch) cos(roll)),
  /// d = n_B.z() * z0: the plane z' = z0 of a frame rotated by Ry(pitch) Rx(roll) from the body.
  /// pitch > 0 makes the ground fall away ahead (z = z0 - tan(pitch) x for roll = 0, a downhill
  /// slope); roll > 0 makes it rise to the left (z = z0 + tan(roll) y for pitch = 0).
  static GroundPlane fromRollPitch(double roll, double pitch, double z0 = 0.0);

  /// Signed distance n_B . p_B - d (m), positive above the plane.
  double signedDistance(const Eigen::Vector3d& p_B) const { return n_B.dot(p_B) - d; }

  /// The same plane expressed in a frame X whose pose in the body frame is T_B_X:
  ///   n_X = R_B_X^T n_B,  d_X = d - n_B . t_B_X   (so n_X . p_X = d_X).
  /// For a camera above the ground d_S = -(height of the camera over the plane) < 0.
  void expressIn(const SE3d& T_B_X, Eigen::Vector3d* n_X, double* d_X) const;
};

/// Rotation R_BS of a level camera looking forward along +x_B: columns [x_S y_S z_S] =
/// [-y_B, -z_B, x_B] (image right = vehicle right, image down = down).
Eigen::Matrix3d levelCameraRotation();

/// Pose T_BS of a camera mounted at (x, y, z) in the body frame looking forward along +x_B,
/// pitched down by pitch_down (rad; pi/2: looking straight down, image top towards +x_B),
/// rolled by roll and yawed by yaw about the body axes:
///   R_BS = Rz(yaw) Ry(pitch_down) Rx(roll) levelCameraRotation().
SE3d cameraMountPose(double x, double y, double z, double pitch_down, double yaw = 0.0,
                     double roll = 0.0);

/// The mounting angles (roll, pitch_down, yaw) of cameraMountPose for a camera pose (rad).
Eigen::Vector3d cameraMountAngles(const SE3d& T_BS);

/// Intersects a camera ray (ray_S in the camera frame, any length) with the plane:
///   o = t_BS, r = R_BS ray_S, s = (d - n_B . o) / (n_B . r), p_B = o + s r.
/// Empty when the ray is parallel to the plane (|n_B . r| < 1e-12 |r|) or the intersection is
/// behind the camera (s <= 0), i.e. above the horizon for a camera over the ground.
std::optional<Eigen::Vector3d> rayToGround(const SE3d& T_BS, const Eigen::Vector3d& ray_S,
                                           const GroundPlane& plane = {});

/// The ground point seen at distorted pixel uv: cam.unproject, then rayToGround. Empty where
/// unprojection fails or the ray misses the plane. Pixels outside the image are allowed.
std::optional<Eigen::Vector3d> pixelToGround(const Camera& cam, const SE3d& T_BS,
                                             const Eigen::Vector2d& uv,
                                             const GroundPlane& plane = {});

/// The distorted pixel of a body-frame point (on the ground or not): cam.project(T_BS^-1 p_B).
/// Empty where projection fails (behind the camera, ...). The pixel may lie outside the image
/// (check with Camera::inImage).
std::optional<Eigen::Vector2d> groundToPixel(const Camera& cam, const SE3d& T_BS,
                                             const Eigen::Vector3d& p_B);

/// Euclidean homography of a plane seen from two camera poses (the OpenCV homography
/// tutorial's form, with the plane n_c1 . p_c1 = d_c1 in camera 1 and p_c2 = R p_c1 + t):
///   2H1 = 2R1 + 2t1 n_c1^T / d_c1,   and p_c2 = 2H1 p_c1 exactly for points on the plane.
/// (With n pointing from the plane towards camera 1, d_c1 = -h1 < 0, this is the textbook
/// R - t n^T / h1.) Throws InvalidArgument when d_c1 is zero or not finite.
Eigen::Matrix3d euclideanHomography(const Eigen::Matrix3d& R_c2_c1, const Eigen::Vector3d& t_c2_c1,
                                    const Eigen::Vector3d& n_c1, double d_c1);
Eigen::Matrix3d euclideanHomography(const SE3d& T_c2_c1, const Eigen::Vector3d& n_c1, double d_c1);

/// Pixel homography from a Euclidean one: G = K2 H K1^-1 (not normalised).
Eigen::Matrix3d projectiveHomography(const Eigen::Matrix3d& H_c2_c1, const Eigen::Matrix3d& K1,
                                     const Eigen::Matrix3d& K2);

/// H / H(2,2). Throws InvalidArgument when |H(2,2)| is below 1e-12 times the norm of H.
Eigen::Matrix3d normalizeHomography(const Eigen::Matrix3d& H);

/// Ground-plane homography between two vehicle poses: maps undistorted pixels (of the ideal
/// pinhole camera K) of image 1 to those of image 2, for points on the ground:
///   T_c2_c1 = T_BS^-1 * T_b1_b2^-1 * T_BS,   (n_c1, d_c1) = plane_b1.expressIn(T_BS),
///   H = K (R_c2_c1 + t_c2_c1 n_c1^T / d_c1) K^-1,   [u2 v2 1]^T ~ H [u1 v1 1]^T.
/// plane_b1 is the ground in the body frame at time 1. Not normalised (scale as above).
/// Throws InvalidArgument when the camera lies on the plane.
Eigen::Matrix3d groundHomography(const Eigen::Matrix3d& K, const SE3d& T_BS, const SE3d& T_b1_b2,
                                 const GroundPlane& plane_b1 = {});

/// Applies a homography to a pixel: (h0 / h2, h1 / h2) with h = H [u v 1]^T; empty when
/// h2 is zero (the point maps to infinity).
std::optional<Eigen::Vector2d> applyHomography(const Eigen::Matrix3d& H, const Eigen::Vector2d& uv);

}  // namespace agrivo
