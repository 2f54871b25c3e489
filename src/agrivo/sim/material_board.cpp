// A calibration chessboard lying on the ground (material_library.h: ChessboardParams).

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "agrivo/core/error.h"
#include "agrivo/sim/material_library.h"

namespace agrivo::sim {
namespace {

// Integral of the square wave q (q = +1 on [0, s), -1 on [s, 2s), period 2 s) from 0 to x:
// a triangle wave.
double squareWaveIntegral(double x, double s) {
  const double period = 2.0 * s;
  double u = std::fmod(x, period);
  if (u < 0.0) u += period;
  return u < s ? u : period - u;
}

class ChessboardMaterial final : public Material {
 public:
  ChessboardMaterial(const ChessboardParams& p, MaterialPtr background) : p_(p), bg_(std::move(background)) {
    ex_x_ = std::cos(p.yaw);
    ex_y_ = std::sin(p.yaw);
  }

  std::string name() const override { return "chessboard" + (bg_ ? "_on_" + bg_->name() : std::string()); }

  double finestTexel() const override {
    const double own = p_.square_m / 64.0;
    return bg_ ? std::min(own, bg_->finestTexel()) : own;
  }
  double minHeight() const override { return std::min(bg_ ? bg_->minHeight() : 0.0, p_.thickness_m); }
  double maxHeight() const override { return std::max(bg_ ? bg_->maxHeight() : 0.0, p_.thickness_m); }

  void fillTile(const TileRequest& req, float* albedo, float* height) const override {
    const std::size_t count = static_cast<std::size_t>(req.n) * static_cast<std::size_t>(req.n);
    if (bg_) {
      bg_->fillTile(req, albedo, height);
    } else {
      std::fill(albedo, albedo + count, 0.3f);
      std::fill(height, height + count, 0.0f);
    }
    const double s = p_.square_m, t = req.texel_m, h = 0.5 * t;
    // Board extents in board coordinates: squares [-s, cols s] x [-s, rows s], plus margin.
    const double cx0 = -s, cx1 = p_.cols * s, cy0 = -s, cy1 = p_.rows * s;
    const double bx0 = cx0 - p_.margin_m, bx1 = cx1 + p_.margin_m;
    const double by0 = cy0 - p_.margin_m, by1 = cy1 + p_.margin_m;
    const double reach = std::hypot(bx1 - bx0, by1 - by0) + 2.0 * t;
    // Quick reject of tiles far from the board.
    const double tile_cx = req.x0 + 0.5 * req.n * t, tile_cy = req.y0 + 0.5 * req.n * t;
    const double mid_x = p_.origin_x + 0.5 * (bx0 + bx1) * ex_x_ + 0.5 * (by0 + by1) * ex_y_;
    const double mid_y = p_.origin_y + 0.5 * (bx0 + bx1) * ex_y_ - 0.5 * (by0 + by1) * ex_x_;
    if (std::hypot(tile_cx - mid_x, tile_cy - mid_y) > 0.5 * reach + 0.75 * req.n * t) return;
    const double area = t * t;
    for (int j = 0; j < req.n; ++j)
      for (int i = 0; i < req.n; ++i) {
        const double wx = req.x0 + (i + 0.5) * t - p_.origin_x;
        const double wy = req.y0 + (j + 0.5) * t - p_.origin_y;
        // Board coordinates: e_x = (c, s), e_y = (s, -c).
        const double u = wx * ex_x_ + wy * ex_y_;
        const double v = wx * ex_y_ - wy * ex_x_;
        const double ou0 = std::max(u - h, bx0), ou1 = std::min(u + h, bx1);
        const double ov0 = std::max(v - h, by0), ov1 = std::min(v + h, by1);
        if (ou1 <= ou0 || ov1 <= ov0) continue;
        const double board_cover = (ou1 - ou0) * (ov1 - ov0) / area;
        const double qu0 = std::max(u - h, cx0), qu1 = std::min(u + h, cx1);
        const double qv0 = std::max(v - h, cy0), qv1 = std::min(v + h, cy1);
        double black = 0.0, checker = 0.0;
        if (qu1 > qu0 && qv1 > qv0) {
          checker = (qu1 - qu0) * (qv1 - qv0);
          // Black where q(u) q(v) = +1, q relative to the squares' lower corner -s (cell -1 is
          // odd, so q(x) = -sq(x + s)): black area = (A + Qu Qv) / 2 with Qu = int q du.
          const double Qu = -(squareWaveIntegral(qu1 - cx0, s) - squareWaveIntegral(qu0 - cx0, s));
          const double Qv = -(squareWaveIntegral(qv1 - cy0, s) - squareWaveIntegral(qv0 - cy0, s));
          black = 0.5 * (checker + Qu * Qv);
        }
        const double board_area = board_cover * area;
        const double board_albedo = (black * p_.black_albedo + (board_area - black) * p_.white_albedo) / area;
        const std::size_t k = static_cast<std::size_t>(j) * static_cast<std::size_t>(req.n) + static_cast<std::size_t>(i);
        albedo[k] = static_cast<float>(static_cast<double>(albedo[k]) * (1.0 - board_cover) + board_albedo);
        height[k] = static_cast<float>(static_cast<double>(height[k]) * (1.0 - board_cover) + p_.thickness_m * board_cover);
      }
  }

 private:
  ChessboardParams p_;
  MaterialPtr bg_;
  double ex_x_ = 1.0, ex_y_ = 0.0;
};

}  // namespace

MaterialPtr makeChessboard(const ChessboardParams& p, MaterialPtr background) {
  if (p.cols < 2 || p.rows < 2) throw InvalidArgument("chessboard: at least 2x2 inner corners");
  if (!(p.square_m > 0.0) || !(p.margin_m >= 0.0) || !std::isfinite(p.square_m) || !std::isfinite(p.margin_m))
    throw InvalidArgument("chessboard: square size must be positive and the margin not negative");
  if (!std::isfinite(p.origin_x) || !std::isfinite(p.origin_y) || !std::isfinite(p.yaw) ||
      !std::isfinite(p.thickness_m) || p.thickness_m < 0.0)
    throw InvalidArgument("chessboard: pose and thickness must be finite (thickness >= 0)");
  if (p.black_albedo < 0.0 || p.white_albedo > 1.0 || !(p.black_albedo < p.white_albedo))
    throw InvalidArgument("chessboard: need 0 <= black_albedo < white_albedo <= 1");
  return std::make_shared<ChessboardMaterial>(p, std::move(background));
}

}  // namespace agrivo::sim
