#pragma once

// Private to the world/renderer: a small, fully specified PRNG so that worlds, textures and
// conditions are bit-identical on every platform (std:: distributions are not).

#include <cmath>
#include <cstdint>

namespace divsnav::sim::detail {

/// \brief splitmix64 finaliser: a good 64-bit mix of \a x.
[[nodiscard]] constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// \brief Hash of a seed and up to three integers.
[[nodiscard]] constexpr std::uint64_t hash64(std::uint64_t seed, std::uint64_t a,
                                             std::uint64_t b = 0, std::uint64_t c = 0) {
  return mix64(mix64(mix64(mix64(seed) ^ a) ^ (b * 0x632be59bd9b4e019ULL)) ^
               (c * 0x85ebca77c2b2ae63ULL));
}

/// \brief Uniform double in [0, 1) from a hash value.
[[nodiscard]] constexpr double unitFromHash(std::uint64_t h) {
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

/// \brief Sequential generator (splitmix64 stream). Deterministic, allocation-free.
class Rng {
 public:
  explicit constexpr Rng(std::uint64_t seed) : state_(mix64(seed ^ 0x5bd1e995ULL)) {}
  constexpr std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// \brief Uniform in [0, 1).
  constexpr double unit() { return unitFromHash(next()); }
  /// \brief Uniform in [lo, hi).
  constexpr double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  /// \brief Uniform integer in [lo, hi] (hi >= lo).
  constexpr int integer(int lo, int hi) {
    return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  /// \brief True with probability p.
  constexpr bool chance(double p) { return unit() < p; }
  /// \brief Standard normal (Box-Muller).
  double normal() {
    const double u1 = 1.0 - unit();
    const double u2 = unit();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::uint64_t state_;
};

}  // namespace divsnav::sim::detail
