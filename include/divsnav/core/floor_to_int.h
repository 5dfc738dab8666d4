#pragma once

namespace divsnav::core {

/// \brief ⌊x⌋ as an int, for finite \a x within int's range (the caller clamps): truncation,
/// less one below zero. The same value as static_cast<int>(std::floor(x)), without the libm
/// call std::floor is on baseline x86-64, and a plain conversion the compiler can vectorise
/// (per-column and per-cell loops).
[[nodiscard]] constexpr int floorToInt(double x) {
  const auto truncated = static_cast<int>(x);
  return truncated - (x < truncated ? 1 : 0);
}

}  // namespace divsnav::core
