#include "box_downscale.h"

#include <cstddef>

namespace divsnav::core {

void boxDownscale(const ImageView& frame, int factor, int first_row, int out_width, int out_height,
                  std::uint8_t* out) {
  const auto area = static_cast<unsigned>(factor * factor);
  for (int y = first_row; y < out_height; ++y) {
    std::uint8_t* __restrict row = out + static_cast<std::ptrdiff_t>(y) * out_width;
    if (factor == 2) {
      // Two rows, written out: the form GCC vectorises (a byte pair's sum is a pairwise add).
      const std::uint8_t* __restrict above = frame.row(2 * y);
      const std::uint8_t* __restrict below = frame.row(2 * y + 1);
      for (std::ptrdiff_t x = 0; x < out_width; ++x) {
        const std::ptrdiff_t i = 2 * x;
        const unsigned sum =
            static_cast<unsigned>(above[i]) + above[i + 1] + below[i] + below[i + 1];
        row[x] = static_cast<std::uint8_t>((sum + 2) >> 2);
      }
      continue;
    }
    for (int x = 0; x < out_width; ++x) {
      unsigned sum = 0;
      for (int dy = 0; dy < factor; ++dy) {
        const std::uint8_t* in =
            frame.row(y * factor + dy) + static_cast<std::ptrdiff_t>(factor) * x;
        for (int dx = 0; dx < factor; ++dx) {
          sum += in[dx];
        }
      }
      row[x] = static_cast<std::uint8_t>((sum + area / 2) / area);
    }
  }
}

}  // namespace divsnav::core
