#pragma once
// Renders a chessboard lying on the ground for a camera of known T_BS (tests of calib).
#include <memory>
#include <opencv2/core.hpp>

#include "agrivo/calib/ground.h"
#include "agrivo/sim/material_library.h"
#include "agrivo/sim/renderer.h"
#include "agrivo/sim/sensor.h"

namespace agrivo::test {

/// A board with inner corner 0 at (x, y) on the ground (body = world), x axis at yaw.
inline sim::ChessboardParams boardAt(double x, double y, double yaw, double square_m, int cols = 9, int rows = 6) {
  sim::ChessboardParams p;
  p.cols = cols;
  p.rows = rows;
  p.square_m = square_m;
  p.margin_m = 0.5 * square_m;
  p.origin_x = x;
  p.origin_y = y;
  p.yaw = yaw;
  return p;
}

/// 8-bit image of the board over a concrete floor, seen by cam at T_BS with the body at the
/// world origin; sensor noise seeded by seed.
inline cv::Mat renderBoard(const Camera& cam, const SE3d& T_BS, const sim::ChessboardParams& board,
                           std::uint64_t seed, const std::string& floor = "concrete") {
  auto scene = std::make_shared<sim::Scene>();
  scene->ground = std::make_shared<sim::Terrain>(sim::makeChessboard(board, sim::makeMaterial(floor, seed)));
  sim::RenderOptions ro;
  ro.supersampling = 2;
  sim::Renderer renderer(scene, cam, T_BS, ro);
  const cv::Mat radiance = renderer.renderRadiance(SE3d(), 0);
  sim::SensorOptions so;
  so.vignetting = 0.1;
  return sim::applySensor(radiance, so, 1.0, seed);
}

inline ImageViewU8 viewOf(const cv::Mat& m) {
  return ImageViewU8(m.data, m.cols, m.rows, static_cast<std::ptrdiff_t>(m.step));
}

}  // namespace agrivo::test
