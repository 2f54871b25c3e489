#pragma once
// The crossing of a ray with one bilinear cell of a height field, shared by the ray march
// (Terrain::Sampler::firstHits) and the rasterized visibility (GroundRaster).

#include <algorithm>
#include <cmath>
#include <limits>

namespace agrivo::sim {

/// The first root in [0, len] of f(tau) = f0 + f1 tau + f2 tau^2 with f0 > 0 (the ray above
/// the surface at the cell's entry), or -1: where the ray, descending through one bilinear
/// cell, meets its surface.
inline double firstBilinearRoot(double f0, double f1, double f2, double len) {
  auto f = [&](double tau) { return f0 + tau * (f1 + tau * f2); };
  double hi = len;
  double f_hi = f(len);
  if (!(f_hi <= 0.0)) {
    // Above the surface at both ends: a crossing needs a convex f dipping below zero.
    if (!(f2 > 0.0)) return -1.0;
    const double tv = -f1 / (2.0 * f2);
    if (!(tv > 0.0 && tv < len)) return -1.0;
    const double f_v = f(tv);
    if (!(f_v <= 0.0)) return -1.0;
    hi = tv;
    f_hi = f_v;
  }
  // f(0) > 0 >= f(hi): one root in between. Linear interpolation is exact when f2 = 0;
  // otherwise the stable quadratic formula, its root in [0, hi] taken (or, should rounding
  // leave none there, the linear one).
  double tau = -1.0;
  if (std::fabs(f2) * hi * hi > 1e-9 * (std::fabs(f0) + std::fabs(f_hi))) {
    const double disc = std::max(0.0, f1 * f1 - 4.0 * f2 * f0);
    const double q = -0.5 * (f1 + std::copysign(std::sqrt(disc), f1));
    const double r1 = q / f2, r2 = q != 0.0 ? f0 / q : r1;
    const double slack = 1e-9 * hi + 1e-15;
    double best = std::numeric_limits<double>::infinity();
    if (r1 >= -slack && r1 <= hi + slack) best = r1;
    if (r2 >= -slack && r2 <= hi + slack) best = std::min(best, r2);
    if (best < std::numeric_limits<double>::infinity()) tau = std::clamp(best, 0.0, hi);
  }
  return tau >= 0.0 ? tau : f0 * hi / (f0 - f_hi);
}

}  // namespace agrivo::sim
