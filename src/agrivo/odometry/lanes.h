#pragma once
// Four float lanes for the odometers' inner loops (internal): GCC/Clang vector extension, one
// SSE or NEON register; the compiler emits the target's own instructions.
#include <cstdint>
#include <cstring>

namespace agrivo::lanes {

using Lanes = float __attribute__((vector_size(16)));
using LanesI = std::int32_t __attribute__((vector_size(16)));
constexpr std::size_t kLanes = 4;

/// Four floats from p (any alignment).
inline Lanes load(const float* p) {
  Lanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

/// The lanes' sum, in double.
inline double sum(const Lanes& v) {
  return static_cast<double>(v[0]) + static_cast<double>(v[1]) + static_cast<double>(v[2]) + static_cast<double>(v[3]);
}

}  // namespace agrivo::lanes
