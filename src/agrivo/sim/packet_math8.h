#pragma once
// The eight-lane vectors of packet_math.h's templates (Lanes<8>): 8-vectors of doubles, one
// AVX-512 register each, and the operations that differ from four lanes (masks, floor, square
// root, the loads and stores of eight rays' triples done as two fours).
//
// Include it only on x86-64, inside a `#pragma GCC target("avx512f,avx512dq,avx512vl")`
// region, after packet_math.h and <immintrin.h>; its functions are called only where the CPU
// has those (Terrain::Sampler::eightLanesAvailable). Its names have internal linkage.

namespace agrivo::sim {
namespace {

typedef double D8 __attribute__((vector_size(64)));
typedef std::int64_t I8 __attribute__((vector_size(64)));
typedef std::uint64_t U8 __attribute__((vector_size(64)));
typedef float F8 __attribute__((vector_size(32)));
typedef std::int32_t J8 __attribute__((vector_size(32)));

template <>
struct Lanes<8> {
  static constexpr int kCount = 8;
  using D = D8;
  using I = I8;
  using U = U8;
  using F = F8;
  using J = J8;
  static D splat(double x) { return D{} + x; }
  static I splatI(std::int64_t x) { return I{} + x; }
  static U splatU(std::uint64_t x) { return U{} + x; }
  // The lanes' sign bits (a mask's lanes are all ones or all zeros), lane k at bit k.
  static int movemask(I m) { return static_cast<int>(_mm512_movepi64_mask(reinterpret_cast<__m512i>(m))); }
  static bool any(I m) { return movemask(m) != 0; }
  static D floor(D x) {
    return reinterpret_cast<D>(_mm512_mask_roundscale_pd(reinterpret_cast<__m512d>(x), 0xFF,
                                                         reinterpret_cast<__m512d>(x), 0x09));
  }
  // Correctly rounded, as std::sqrt is, lane by lane.
  static D sqrt(D x) {
    return reinterpret_cast<D>(_mm512_mask_sqrt_pd(reinterpret_cast<__m512d>(x), 0xFF, reinterpret_cast<__m512d>(x)));
  }
};
// Lanes 0-3 (h = 0) or 4-7 (h = 1) of an 8-vector.
inline D4 half(D8 v, int h) {
  return h == 0 ? __builtin_shufflevector(v, v, 0, 1, 2, 3) : __builtin_shufflevector(v, v, 4, 5, 6, 7);
}
inline I4 half(I8 v, int h) {
  return h == 0 ? __builtin_shufflevector(v, v, 0, 1, 2, 3) : __builtin_shufflevector(v, v, 4, 5, 6, 7);
}
inline D8 joinHalves(D4 lo, D4 hi) { return __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7); }

// storeHits (packet_math.h) for eight consecutive hits, as two fours.
inline void storeHits(Terrain::Sampler::SurfaceHit* out, I8 hit, D8 t, D8 dzdx, D8 dzdy) {
  storeHits(out, half(hit, 0), half(t, 0), half(dzdx, 0), half(dzdy, 0));
  storeHits(out + 4, half(hit, 1), half(t, 1), half(dzdx, 1), half(dzdy, 1));
}

// loadDirs (packet_math.h) for eight consecutive directions, as two fours.
inline void loadDirs(const Eigen::Vector3d* d, D8* x, D8* y, D8* z) {
  D4 x0, y0, z0, x1, y1, z1;
  loadDirs(d, &x0, &y0, &z0);
  loadDirs(d + 4, &x1, &y1, &z1);
  *x = joinHalves(x0, x1);
  *y = joinHalves(y0, y1);
  *z = joinHalves(z0, z1);
}

}  // namespace
}  // namespace agrivo::sim
