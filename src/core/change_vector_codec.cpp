#include "divsnav/core/change_vector_codec.h"

#include <algorithm>
#include <cmath>

namespace divsnav::core {

float encodeChangeVector(std::span<const ChangeValue> vector, std::span<std::uint16_t> codes) {
  float largest = 0.0F;
  for (const ChangeValue v : vector) {
    if (v > largest) {  // NaN compares false and is skipped
      largest = v;
    }
  }
  const std::size_t n = std::min(vector.size(), codes.size());
  if (!(largest > 0.0F) || !std::isfinite(largest)) {
    std::fill(codes.begin(), codes.end(), std::uint16_t{0});
    return 0.0F;
  }
  const double scale = static_cast<double>(largest) / 65535.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double v = vector[i] > 0.0F ? static_cast<double>(vector[i]) : 0.0;
    codes[i] = static_cast<std::uint16_t>(std::min(65535.0, std::round(v / scale)));
  }
  return static_cast<float>(scale);
}

void decodeChangeVector(std::span<const std::uint16_t> codes, float scale,
                        std::span<ChangeValue> out) {
  const std::size_t n = std::min(codes.size(), out.size());
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = static_cast<ChangeValue>(codes[i]) * scale;
  }
}

}  // namespace divsnav::core
