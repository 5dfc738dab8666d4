#pragma once

// Synthetic camera frames for the navigation tests: every column of frame k has its own
// pseudo-random gray level, so successive frames differ everywhere and a replay sequence made
// of the same frames moved sideways by p pixels has change vectors moved by p · d / width bins.

#include <cstdint>
#include <vector>

#include "divsnav/core/image_view.h"

namespace divsnav::nav::test {

class SyntheticSequence {
 public:
  static constexpr int kWidth = 100;  // 2 pixels per bin at d = 50
  static constexpr int kHeight = 40;

  /// Frame \a k with its content moved \a shift_px pixels to the right (new columns on the
  /// left are filled from an unrelated pattern).
  const core::ImageView& frame(int k, int shift_px) {
    pixels_.resize(static_cast<std::size_t>(kWidth * kHeight));
    for (int x = 0; x < kWidth; ++x) {
      const int source = x - shift_px;
      const std::uint8_t v =
          source >= 0 && source < kWidth ? level(source, k) : level(source + 7919, k + 104729);
      for (int y = 0; y < kHeight; ++y) {
        pixels_[static_cast<std::size_t>(y * kWidth + x)] = v;
      }
    }
    view_ = core::ImageView{pixels_.data(), kWidth, kHeight, kWidth};
    return view_;
  }

 private:
  static std::uint8_t level(int x, int k) {
    std::uint32_t h =
        static_cast<std::uint32_t>(x) * 2654435761u ^ static_cast<std::uint32_t>(k) * 2246822519u;
    h ^= h >> 15;
    h *= 2654435761u;
    h ^= h >> 13;
    return static_cast<std::uint8_t>(h >> 24);
  }
  std::vector<std::uint8_t> pixels_;
  core::ImageView view_{};
};

}  // namespace divsnav::nav::test
