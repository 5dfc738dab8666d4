#pragma once

// Unit conversion constants, written once. Quantities carry their unit in their name
// (STYLE.md habit 2): angle_rad = angle_deg * kRadPerDeg, time_s = nsToS(time_ns).
// Pure constants, no Linux header: the core method and everything above it may use them.

#include <cstdint>
#include <numbers>

namespace divsnav::core {

inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;  ///< radians per degree
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;  ///< degrees per radian

inline constexpr std::int64_t kNsPerS = 1'000'000'000;  ///< nanoseconds per second
inline constexpr std::int64_t kNsPerMs = 1'000'000;     ///< nanoseconds per millisecond
inline constexpr std::int64_t kNsPerUs = 1'000;         ///< nanoseconds per microsecond

/// \brief \a duration_ns in seconds: a division by 1e9, correctly rounded (multiplying by 1e-9
/// instead can differ in the last bit, which matters where results must be bit-identical).
[[nodiscard]] constexpr double nsToS(std::int64_t duration_ns) {
  return static_cast<double>(duration_ns) / static_cast<double>(kNsPerS);
}

}  // namespace divsnav::core
