#pragma once

#include <cstddef>
#include <cstdint>

namespace divsnav::core {

/// \brief A borrowed, read-only 8-bit grayscale image.
///
/// The view does not own its pixels; the caller keeps them alive while the view is used.
/// Rows are `stride_bytes` apart (stride_bytes >= width).
struct ImageView {
  const std::uint8_t* data = nullptr;  ///< first pixel of row 0
  int width = 0;                       ///< columns, pixels
  int height = 0;                      ///< rows, pixels
  std::ptrdiff_t stride_bytes = 0;     ///< distance between the starts of two rows, bytes

  /// \brief The first pixel of row \a y (0 <= y < height).
  [[nodiscard]] const std::uint8_t* row(int y) const { return data + y * stride_bytes; }
  /// \brief True when the view points at pixels and has a usable geometry.
  [[nodiscard]] bool valid() const {
    return data != nullptr && width > 0 && height > 0 && stride_bytes >= width;
  }
};

}  // namespace divsnav::core
