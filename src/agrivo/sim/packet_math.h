#pragma once
// Vector-lane helpers shared by the ray march's packets (terrain_packets*.cpp) and the raster's
// packet hits (ground_raster_packets.cpp): 4-vectors of doubles and their masks (GCC's generic
// vectors, one AVX2 register each), and the crossing of several rays with their bilinear
// cells. The crossing and the march's helpers are templates over the lane count (Lanes<4>
// here; Lanes<8>, 8-vectors in one AVX-512 register, in packet_math8.h), so that the march is
// one source at both widths; each lane does the same operations at either width.
//
// Include it only on x86-64, inside a `#pragma GCC target("avx2")` region (or a wider one),
// after every other header: its functions are compiled for that target and called only where
// the CPU has it (Terrain::Sampler::packetMarchAvailable). It includes no header itself (it
// needs <cstdint> and <limits>, and agrivo/sim/terrain.h, before it), so that no template of the
// standard library is instantiated for AVX2: an out-of-line copy compiled for AVX2 could be the
// one the linker keeps for the whole program. Its names have internal linkage.

namespace agrivo::sim {
namespace {

typedef double D4 __attribute__((vector_size(32)));
typedef std::int64_t I4 __attribute__((vector_size(32)));
typedef float F4 __attribute__((vector_size(16)));
typedef std::int32_t J4 __attribute__((vector_size(16)));

constexpr double kInf = std::numeric_limits<double>::infinity();

inline D4 splat(double x) { return D4{x, x, x, x}; }
inline I4 splatI(std::int64_t x) { return I4{x, x, x, x}; }
typedef std::uint64_t U4 __attribute__((vector_size(32)));
inline int movemask(I4 m) { return __builtin_ia32_movmskpd256((D4)m); }
inline bool any(I4 m) { return movemask(m) != 0; }
inline U4 splatU(std::uint64_t x) { return U4{x, x, x, x}; }
// floor, lane by lane (exact).
inline D4 floorv(D4 x) {
  return __builtin_ia32_roundpd256(x, 0x09);  // _MM_FROUND_FLOOR | _MM_FROUND_NO_EXC
}
// The vector types of a lane count and their width-specific operations (4: AVX2; 8:
// packet_math8.h), for the templates below and the march (terrain_packets_lanes.h).
template <int kLanes>
struct Lanes;
template <>
struct Lanes<4> {
  static constexpr int kCount = 4;
  using D = D4;  // doubles
  using I = I4;  // their masks (all bits set or none), and 64-bit integers
  using U = U4;
  using F = F4;  // floats
  using J = J4;  // 32-bit integers
  static D splat(double x) { return agrivo::sim::splat(x); }
  static I splatI(std::int64_t x) { return agrivo::sim::splatI(x); }
  static U splatU(std::uint64_t x) { return agrivo::sim::splatU(x); }
  static int movemask(I m) { return agrivo::sim::movemask(m); }
  static bool any(I m) { return agrivo::sim::any(m); }
  static D floor(D x) { return floorv(x); }
  static D sqrt(D x) { return __builtin_ia32_sqrtpd256(x); }  // correctly rounded, as std::sqrt
};
// The lane traits of a vector (of doubles, floats or integers): those of its element count.
template <class T>
struct LanesOf {
  using type = Lanes<static_cast<int>(sizeof(T) / sizeof(T{}[0]))>;
};
template <class D>
using MaskOf = typename LanesOf<D>::type::I;

// floorTexel (terrain.h) lane by lane: the same shift by 2^31, so the same cell.
template <class D>
inline D floorTexelv(D g) {
  using V = typename LanesOf<D>::type;
  const D offset = V::splat(2147483648.0);
  return V::floor(g + offset) - offset;
}

// std::min(a, b) and std::max(a, b), lane by lane (the same operand returned on ties).
template <class D>
inline D vmin(D a, D b) {
  return b < a ? b : a;
}
template <class D>
inline D vmax(D a, D b) {
  return a < b ? b : a;
}
template <class D>
inline D vabs(D a) {
  using V = typename LanesOf<D>::type;
  return (D)((MaskOf<D>)a & V::splatI(0x7FFFFFFFFFFFFFFF));
}
template <class D>
inline D vcopysign(D mag, D sign) {
  using V = typename LanesOf<D>::type;
  return (D)(((MaskOf<D>)mag & V::splatI(0x7FFFFFFFFFFFFFFF)) |
             ((MaskOf<D>)sign & V::splatI(static_cast<std::int64_t>(0x8000000000000000ull))));
}

// Terrain::Sampler::levelFor lane by lane, from r = footprint / finest texel: the same
// piecewise-linear log2 read off the bits of r (r > 1 is finite or +inf), at most max_level.
template <class D>
inline D levelsFor(D r, double max_level) {
  using V = typename LanesOf<D>::type;
  using U = typename V::U;
  const U bits = (U)r;
  const D e = (D)((bits >> 52) | V::splatU(0x4330000000000000ull)) - V::splat(4503599627370496.0 + 1023.0);
  const D m = (D)((bits & V::splatU(0x000FFFFFFFFFFFFFull)) | V::splatU(0x3FF0000000000000ull));
  return vmin(r > V::splat(1.0) ? e + (m - 1.0) : V::splat(0.0), V::splat(max_level));
}

// The first part of firstBilinearRoot (bilinear_root.h) lane by lane: where the ray is below
// the surface again within [0, len] (hi: the cell's exit, or the vertex of a convex f that dips
// below zero before it, f_hi = f(hi)), and the lanes where it is not (none: no root there).
template <class D>
struct RootBracketOf {
  D hi, f_hi;
  MaskOf<D> none;
};
using RootBracket = RootBracketOf<D4>;
// f(tau) = f0 + f1 tau + f2 tau^2, in firstBilinearRoot's order (both brackets below take it
// from here, so their f(len) is the same to the bit).
template <class D>
inline D quadraticAt(D f0, D f1, D f2, D tau) {
  return f0 + tau * (f1 + tau * f2);
}
template <class D>
inline RootBracketOf<D> bracketBilinearRoots(D f0, D f1, D f2, D len) {
  using V = typename LanesOf<D>::type;
  using I = typename V::I;
  const D zero = V::splat(0.0);
  auto f = [&](D tau) { return quadraticAt(f0, f1, f2, tau); };
  const D f_len = f(len);
  const I above = ~(f_len <= zero);
  const D tv = -f1 / (V::splat(2.0) * f2);
  const D f_v = f(tv);
  const I dips = (f2 > zero) & (tv > zero) & (tv < len) & (f_v <= zero);
  return {above ? tv : len, above ? f_v : f_len, above & ~dips};
}

// bracketBilinearRoots for the lanes of `lanes` that start above the surface (f0 > 0), without
// its division where none of them can dip: where f(len) <= 0 the bracket is [0, len] as
// there, and a convex f above zero at both ends dips below it between them only if its
// vertex -f1 / (2 f2) lies in (0, len) and f1^2 >= 4 f0 f2. Those two are tested first with
// a relative margin of 1e-6, far wider than the rounding of the quotient and of f at the
// vertex (a few units of 2^-53), so that a lane which dips by bracketBilinearRoots' own
// operations always passes them (for heights in metres and steps in texels, whose products
// are not subnormal); only then is the bracket taken with its division, the same operations.
// A dip is rare (about 1 in 2000 of the lanes above at both ends, over soil and sand), so
// the branch is well predicted, and the next step of a march no longer waits on a division.
// The other lanes' hi and f_hi are len and f(len), not bracketBilinearRoots' (unused there).
template <class D>
inline RootBracketOf<D> bracketBilinearRootsUnlessDips(D f0, D f1, D f2, D len, MaskOf<D> lanes) {
  using V = typename LanesOf<D>::type;
  using I = typename V::I;
  const D zero = V::splat(0.0);
  const D f_len = quadraticAt(f0, f1, f2, len);
  const I above = ~(f_len <= zero);
  const I may_dip = lanes & above & (f0 > zero) & (f2 > zero) & (f1 < zero) &
                    (-f1 <= V::splat(2.000002) * f2 * len) &
                    (f1 * f1 * V::splat(1.000001) >= V::splat(4.0) * f0 * f2);
  if (V::any(may_dip)) return bracketBilinearRoots(f0, f1, f2, len);
  return {len, f_len, above};
}

// The rest of firstBilinearRoot lane by lane, from a bracket: the same operations, the
// branches taken as selects.
template <class D>
inline D firstBilinearRoots(D f0, D f1, D f2, const RootBracketOf<D>& bracket) {
  using V = typename LanesOf<D>::type;
  using I = typename V::I;
  const D zero = V::splat(0.0), minus_one = V::splat(-1.0);
  const D hi = bracket.hi, f_hi = bracket.f_hi;
  const I none = bracket.none;
  const I quadratic = vabs(f2) * hi * hi > V::splat(1e-9) * (vabs(f0) + vabs(f_hi));
  const D disc = vmax(zero, f1 * f1 - V::splat(4.0) * f2 * f0);
  // (Correctly rounded, as std::sqrt is, lane by lane; disc >= 0, so no errno path.)
  const D root = V::sqrt(disc);
  const D q = V::splat(-0.5) * (f1 + vcopysign(root, f1));
  const D r1 = q / f2;
  const D r2 = q != zero ? f0 / q : r1;
  const D slack = V::splat(1e-9) * hi + V::splat(1e-15);
  D best = V::splat(kInf);
  best = (r1 >= -slack) & (r1 <= hi + slack) ? r1 : best;
  best = (r2 >= -slack) & (r2 <= hi + slack) ? vmin(best, r2) : best;
  // std::clamp(best, 0, hi)
  const D clamped = best < zero ? zero : (hi < best ? hi : best);
  D tau = quadratic & (best < V::splat(kInf)) ? clamped : minus_one;
  // (The secant's division only where a lane that crosses takes it: mostly none does.)
  if (V::any((tau < zero) & ~none)) tau = tau >= zero ? tau : f0 * hi / (f0 - f_hi);
  return none ? minus_one : tau;
}

// firstBilinearRoot lane by lane.
template <class D>
inline D firstBilinearRoots(D f0, D f1, D f2, D len) {
  return firstBilinearRoots(f0, f1, f2, bracketBilinearRoots(f0, f1, f2, len));
}

// The corner heights of the lanes' bilinear cells: lane l's cell has its corner (i, j) at c[l]
// and the next column (i + 1) stride[l] floats on.
template <class F, int kCount = LanesOf<F>::type::kCount>
inline void cellCorners(const float* const (&c)[kCount], const std::size_t (&stride)[kCount], F* v00, F* v10,
                        F* v01, F* v11) {
  for (int l = 0; l < kCount; ++l) {
    (*v00)[l] = c[l][0];
    (*v10)[l] = c[l][stride[l]];
    (*v01)[l] = c[l][1];
    (*v11)[l] = c[l][stride[l] + 1];
  }
}

// The highest of each lane's four corners (std::max of the pairs, then of the two), as a double.
template <class F>
inline auto cellMax(F v00, F v10, F v01, F v11) {
  const F m0 = v00 < v10 ? v10 : v00, m1 = v01 < v11 ? v11 : v01;
  return __builtin_convertvector(m0 < m1 ? m1 : m0, typename LanesOf<F>::type::D);
}

// A ray's height above each lane's bilinear cell, f0 + f1 tau + f2 tau^2 tau on from where it
// enters the cell at (ua, wa) (in texels from its corner (i, j)) at height z, moving (du, dw)
// texels and dz metres a unit of tau; and the cell's slopes e10, e01 and twist kk (m a texel),
// from which the surface's gradient at the crossing follows.
template <class D>
struct CellCrossingOf {
  D e10, e01, kk, f0, f1, f2;
};
using CellCrossing = CellCrossingOf<D4>;
template <class F, class D>
inline CellCrossingOf<D> cellCrossing(F v00, F v10, F v01, F v11, D ua, D wa, D z, D dz, D du, D dw) {
  const D a00 = __builtin_convertvector(v00, D), a10 = __builtin_convertvector(v10, D),
          a01 = __builtin_convertvector(v01, D), a11 = __builtin_convertvector(v11, D);
  CellCrossingOf<D> c;
  c.e10 = a10 - a00;
  c.e01 = a01 - a00;
  c.kk = a00 - a10 - a01 + a11;
  c.f0 = z - (a00 + c.e10 * ua + c.e01 * wa + c.kk * ua * wa);
  c.f1 = dz - (c.e10 + c.kk * wa) * du - (c.e01 + c.kk * ua) * dw;
  c.f2 = -c.kk * du * dw;
  return c;
}

// out[k] = {t[k], dzdx[k], dzdy[k]} for the lanes k of `hit`, the others left as they are:
// the four SurfaceHits (12 doubles) as three 4-vectors, each blended with what is there, so
// with no branch per lane (a packet's lanes meet the surface in unpredictable orders).
static_assert(sizeof(Terrain::Sampler::SurfaceHit) == 3 * sizeof(double),
              "a SurfaceHit is its three doubles");
inline void storeHits(Terrain::Sampler::SurfaceHit* out, I4 hit, D4 t, D4 dzdx, D4 dzdy) {
  // {t0 x0 y0 t1}, {x1 y1 t2 x2}, {y2 t3 x3 y3} (x: dzdx, y: dzdy) and the lanes they are of.
  const D4 r0 = __builtin_shuffle(__builtin_shuffle(t, dzdx, I4{0, 4, 0, 1}), dzdy, I4{0, 1, 4, 3});
  const D4 r1 = __builtin_shuffle(__builtin_shuffle(dzdx, dzdy, I4{1, 5, 1, 2}), t, I4{0, 1, 6, 3});
  const D4 r2 = __builtin_shuffle(__builtin_shuffle(dzdy, dzdx, I4{2, 2, 7, 3}), t, I4{0, 7, 2, 3});
  const I4 m0 = __builtin_shuffle(hit, I4{0, 0, 0, 1}), m1 = __builtin_shuffle(hit, I4{1, 1, 2, 2}),
           m2 = __builtin_shuffle(hit, I4{2, 3, 3, 3});
  char* p = reinterpret_cast<char*>(out);
  D4 o0, o1, o2;
  std::memcpy(&o0, p, sizeof o0);
  std::memcpy(&o1, p + sizeof o0, sizeof o1);
  std::memcpy(&o2, p + 2 * sizeof o0, sizeof o2);
  o0 = m0 ? r0 : o0;
  o1 = m1 ? r1 : o1;
  o2 = m2 ? r2 : o2;
  std::memcpy(p, &o0, sizeof o0);
  std::memcpy(p + sizeof o0, &o1, sizeof o1);
  std::memcpy(p + 2 * sizeof o0, &o2, sizeof o2);
}

// Four consecutive triples (12 values: the x, y and z of four Vector3d, the t, dzdx and dzdy
// of four SurfaceHits, ...) as three 4-vectors of doubles, moved, not computed; of floats
// (four Vector3f), widened to doubles exactly.
inline void loadTriples(const double* p, D4* a, D4* b, D4* c) {
  D4 u, v, w;  // {a0 b0 c0 a1}, {b1 c1 a2 b2}, {c2 a3 b3 c3}
  std::memcpy(&u, p, sizeof u);
  std::memcpy(&v, p + 4, sizeof v);
  std::memcpy(&w, p + 8, sizeof w);
  *a = __builtin_shuffle(__builtin_shuffle(u, v, I4{0, 3, 6, 0}), w, I4{0, 1, 2, 5});
  *b = __builtin_shuffle(__builtin_shuffle(u, v, I4{1, 4, 7, 0}), w, I4{0, 1, 2, 6});
  *c = __builtin_shuffle(__builtin_shuffle(u, v, I4{2, 5, 0, 0}), w, I4{0, 1, 4, 7});
}
inline void loadTriples(const float* p, D4* a, D4* b, D4* c) {
  F4 u, v, w;
  std::memcpy(&u, p, sizeof u);
  std::memcpy(&v, p + 4, sizeof v);
  std::memcpy(&w, p + 8, sizeof w);
  *a = __builtin_convertvector(__builtin_shuffle(__builtin_shuffle(u, v, J4{0, 3, 6, 0}), w, J4{0, 1, 2, 5}), D4);
  *b = __builtin_convertvector(__builtin_shuffle(__builtin_shuffle(u, v, J4{1, 4, 7, 0}), w, J4{0, 1, 2, 6}), D4);
  *c = __builtin_convertvector(__builtin_shuffle(__builtin_shuffle(u, v, J4{2, 5, 0, 0}), w, J4{0, 1, 4, 7}), D4);
}

// loadTriples' inverse: three 4-vectors written back as four consecutive triples.
inline void storeTriples(double* p, D4 a, D4 b, D4 c) {
  const D4 u = {a[0], b[0], c[0], a[1]}, v = {b[1], c[1], a[2], b[2]}, w = {c[2], a[3], b[3], c[3]};
  std::memcpy(p, &u, sizeof u);
  std::memcpy(p + 4, &v, sizeof v);
  std::memcpy(p + 8, &w, sizeof w);
}

// A group of kLanes shaded rays (shadeHitsLanes, ground_row_packets.cpp, in four lanes and in
// eight): each ray k that met the ground (bit k of met) gets its light irr[k] and the next hit
// index *m, under which its mip levels and point are stored; hit[k] = -1 for the others.
template <int kLanes, class D, class J, class F>
inline void storeShaded(int met, D lit, J level, F blend, J two, D qx, D qy, int* hit, double* irr,
                        Terrain::Sampler::Lod* lods, double* px, double* py, int* m) {
  for (int k = 0; k < kLanes; ++k) {
    if (!((met >> k) & 1)) {
      hit[k] = -1;
      continue;
    }
    irr[k] = lit[k];
    lods[*m].level = level[k];
    lods[*m].blend = blend[k];
    lods[*m].two = two[k] != 0;
    px[*m] = qx[k];
    py[*m] = qy[k];
    hit[k] = (*m)++;
  }
}

// The x, y and z of four consecutive directions as three 4-vectors.
static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "a Vector3d is its three doubles");
inline void loadDirs(const Eigen::Vector3d* d, D4* x, D4* y, D4* z) {
  loadTriples(reinterpret_cast<const double*>(d), x, y, z);
}

}  // namespace
}  // namespace agrivo::sim
