#pragma once
// splitmix64 (Steele, Lea, Flood 2014): the portable 64-bit mixer behind every seeded random
// value of agrivo (std:: distributions differ between standard libraries; these do not).

#include <cstdint>

namespace agrivo {

/// splitmix64's finaliser: a bijective 64-bit mix.
inline std::uint64_t splitmix64Finalize(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// One splitmix64 step from state z: finalise(z + golden gamma).
inline std::uint64_t mix64(std::uint64_t z) { return splitmix64Finalize(z + 0x9e3779b97f4a7c15ULL); }

/// The splitmix64 sequence: next() advances the state by the golden gamma and mixes it.
struct SplitMix64 {
  std::uint64_t state = 0;
  std::uint64_t next() { return splitmix64Finalize(state += 0x9e3779b97f4a7c15ULL); }
  /// Uniform in [0, 1) from the top 53 bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

}  // namespace agrivo
