// Uses the installed headers and libraries: exits non-zero if anything is off.
#include <agrivo/camera/camera.h>
#include <agrivo/core/time.h>
#include <agrivo/geometry/se3.h>
#include <iostream>

int main() {
  agrivo::Camera cam;
  cam.width = 640;
  cam.height = 480;
  cam.fx = cam.fy = 500.0;
  cam.cx = 319.5;
  cam.cy = 239.5;
  Eigen::Vector2d uv;
  const bool ok = cam.isValid() && cam.project(Eigen::Vector3d(0.1, 0.0, 1.0), &uv);
  const agrivo::SE3d T = agrivo::SE3d::fromYaw(0.5);
  const bool pose_ok = (T * T.inverse()).translation().norm() < 1e-12;
  const bool time_ok = agrivo::formatSecondsNs(1500000000) == "1.500000000";
  if (!ok || !pose_ok || !time_ok || std::abs(uv.x() - 369.5) > 1e-9) {
    std::cerr << "agrivo consumer: FAILED\n";
    return 1;
  }
  std::cout << "agrivo consumer: installed package works (projected u = " << uv.x() << ")\n";
  return 0;
}
