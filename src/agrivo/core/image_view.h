#pragma once
// Non-owning image views at the API edge (libviso2 / basalt style): a camera driver or a
// robot framework can hand agrivo a pointer, size and stride without going through I/O.

#include <cstddef>
#include <cstdint>

#include "agrivo/core/check.h"

namespace agrivo {

/// A view of a single-channel image of T. Row r starts at data + r * stride_bytes.
/// Pixel (u, v) is column u, row v; see docs/conventions.md for the pixel-centre convention.
template <typename T>
struct ImageView {
  const T* data = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride_bytes = 0;  ///< bytes from one row to the next (>= width * sizeof(T))

  ImageView() = default;
  ImageView(const T* data_, int width_, int height_, std::ptrdiff_t stride_bytes_ = 0)
      : data(data_), width(width_), height(height_),
        stride_bytes(stride_bytes_ > 0 ? stride_bytes_ : static_cast<std::ptrdiff_t>(width_ * sizeof(T))) {}

  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
  bool valid() const {
    return !empty() && stride_bytes >= static_cast<std::ptrdiff_t>(width * sizeof(T));
  }
  const T* row(int v) const {
    return reinterpret_cast<const T*>(reinterpret_cast<const std::uint8_t*>(data) + v * stride_bytes);
  }
  const T& operator()(int u, int v) const { return row(v)[u]; }
  bool contains(int u, int v) const { return u >= 0 && v >= 0 && u < width && v < height; }
};

using ImageViewU8 = ImageView<std::uint8_t>;
using ImageViewF32 = ImageView<float>;

}  // namespace agrivo
