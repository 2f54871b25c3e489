#include "agrivo/camera/undistort.h"

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include "agrivo/core/error.h"

namespace agrivo {

UndistortMaps computeUndistortMaps(const Camera& src, const Eigen::Matrix3d& K_new, int new_width,
                                   int new_height, const Eigen::Matrix3d& R_new_src) {
  std::string why;
  if (!src.isValid(&why)) throw InvalidArgument("computeUndistortMaps: source camera: " + why);
  if (new_width <= 0 || new_height <= 0) {
    std::ostringstream os;
    os << "computeUndistortMaps: new size " << new_width << "x" << new_height << " is not positive";
    throw InvalidArgument(os.str());
  }
  const double det = K_new.determinant();
  if (!K_new.allFinite() || !std::isfinite(det) || std::abs(det) < 1e-12)
    throw InvalidArgument("computeUndistortMaps: K_new is singular or not finite");
  if (!R_new_src.allFinite())
    throw InvalidArgument("computeUndistortMaps: R_new_src is not finite");

  // Source ray of new pixel (u, v): M * [u, v, 1]^T, M = R^T K_new^-1.
  const Eigen::Matrix3d M = R_new_src.transpose() * K_new.inverse();
  UndistortMaps maps;
  maps.map_x.create(new_height, new_width, CV_32FC1);
  maps.map_y.create(new_height, new_width, CV_32FC1);
  Eigen::Vector2d uv;
  for (int v = 0; v < new_height; ++v) {
    float* mx = maps.map_x.ptr<float>(v);
    float* my = maps.map_y.ptr<float>(v);
    const Eigen::Vector3d row_start = M * Eigen::Vector3d(0.0, static_cast<double>(v), 1.0);
    for (int u = 0; u < new_width; ++u) {
      const Eigen::Vector3d p_src = row_start + static_cast<double>(u) * M.col(0);
      if (src.project(p_src, &uv)) {
        mx[u] = static_cast<float>(uv.x());
        my[u] = static_cast<float>(uv.y());
      } else {
        mx[u] = UndistortMaps::kInvalid;
        my[u] = UndistortMaps::kInvalid;
      }
    }
  }
  return maps;
}

UndistortMaps computeUndistortMaps(const Camera& src) {
  return computeUndistortMaps(src, src.K(), src.width, src.height);
}

Camera undistortedCamera(const Eigen::Matrix3d& K_new, int new_width, int new_height) {
  return Camera::pinhole(new_width, new_height, K_new);
}

}  // namespace agrivo
