#pragma once

#include <array>
#include <cstdint>

namespace divsnav::core {

/// \brief A 256-level histogram of an 8-bit image, pixel counts per level.
using Histogram256 = std::array<std::uint32_t, 256>;

/// \brief Otsu's threshold of a histogram (eq. 5), identical to OpenCV 4.6's THRESH_OTSU.
///
/// Returns the level T maximising the between-class variance, using OpenCV's arithmetic and
/// tie-breaking (the lowest level of a run of equal maxima), so that thresholding with
/// `value > T` gives bit-exactly what cv::threshold(…, THRESH_BINARY | THRESH_OTSU) gives.
/// An empty histogram or one with a single occupied level returns 0.
/// Real-time safe.
[[nodiscard]] std::uint8_t otsuThreshold(const Histogram256& histogram);

}  // namespace divsnav::core
