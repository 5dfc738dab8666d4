// The per-pixel kernels, written once as plain loops and compiled once per SimdLevel: GCC
// vectorises them for the baseline (SSE2 on x86-64, NEON on aarch64) and, through the target
// attribute, for AVX2 and AVX-512BW. The level is chosen at run time (defaultSimdLevel()), so a
// binary built for the baseline still uses the wider units where the CPU has them. No
// intrinsics: the loops say what is computed, the compiler picks the instructions, and every
// level's result is the same by construction (and tested: tests/core/test_divs_stream.cpp).
#include "difference_kernels.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <string_view>

namespace divsnav::core {
namespace {

// The loops, inlined into one wrapper per level: the wrapper's target attribute makes GCC
// vectorise the inlined body for that level.
[[gnu::always_inline]] inline void differenceLoop(const std::uint8_t* __restrict current,
                                                  std::uint8_t* __restrict previous,
                                                  std::uint8_t* __restrict d, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t a = current[i];
    const std::uint8_t b = previous[i];
    d[i] = static_cast<std::uint8_t>(a > b ? a - b : b - a);
    previous[i] = a;
  }
}

[[gnu::always_inline]] inline void countAboveLoop(const std::uint8_t* __restrict d, std::size_t n,
                                                  std::uint8_t threshold,
                                                  std::uint16_t* __restrict counts) {
  for (std::size_t i = 0; i < n; ++i) {
    counts[i] = static_cast<std::uint16_t>(counts[i] + (d[i] > threshold ? 1 : 0));
  }
}

[[gnu::always_inline]] inline std::uint32_t pairSumLoop(const std::uint8_t* above,
                                                        const std::uint8_t* below, std::size_t n) {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sum += static_cast<std::uint32_t>(above[i]) + below[i];
  }
  return sum;
}

std::uint32_t pairSumPortable(const std::uint8_t* above, const std::uint8_t* below, std::size_t n,
                              std::size_t /*readable*/) {
  return pairSumLoop(above, below, n);
}

// The footprint loop around an inlined pair sum (\a PairSum: the level's).
template <std::uint32_t (*PairSum)(const std::uint8_t*, const std::uint8_t*, std::size_t,
                                   std::size_t)>
[[gnu::always_inline]] inline void footprintMeansLoop(const FootprintCells& footprints,
                                                      const std::uint8_t* frame,
                                                      std::ptrdiff_t stride_bytes, int width,
                                                      const float* reciprocal,
                                                      std::uint8_t* outside, std::uint8_t* out) {
  for (std::size_t i = 0; i < footprints.cells; ++i) {
    const int row = footprints.row[i];
    if (row < 0) {
      outside[i] = 1;
    }
    if (outside[i] != 0) {
      continue;
    }
    const int begin = footprints.begin[i];
    const int end = footprints.end[i];
    const std::uint8_t* below = frame + row * stride_bytes + begin;
    const std::uint32_t sum =
        PairSum(below - stride_bytes, below, static_cast<std::size_t>(end - begin),
                static_cast<std::size_t>(width - begin));
    // The mean as a multiplication: an integer division per cell would cost more than the
    // rest of this pass.
    const float mean =
        static_cast<float>(sum) * reciprocal[2 * static_cast<std::ptrdiff_t>(end - begin)];
    out[i] = static_cast<std::uint8_t>(mean + 0.5F < 255.0F ? mean + 0.5F : 255.0F);
  }
}

void footprintMeansPortable(const FootprintCells& footprints, const std::uint8_t* frame,
                            std::ptrdiff_t stride_bytes, int width, const float* reciprocal,
                            std::uint8_t* outside, std::uint8_t* out) {
  footprintMeansLoop<pairSumPortable>(footprints, frame, stride_bytes, width, reciprocal, outside,
                                      out);
}

void differencePortable(const std::uint8_t* current, std::uint8_t* previous, std::uint8_t* d,
                        std::size_t n) {
  differenceLoop(current, previous, d, n);
}
void countAbovePortable(const std::uint8_t* d, std::size_t n, std::uint8_t threshold,
                        std::uint16_t* counts) {
  countAboveLoop(d, n, threshold, counts);
}

#if defined(__x86_64__)
[[gnu::target("avx2")]] void differenceAvx2(const std::uint8_t* current, std::uint8_t* previous,
                                            std::uint8_t* d, std::size_t n) {
  differenceLoop(current, previous, d, n);
}
[[gnu::target("avx2")]] void countAboveAvx2(const std::uint8_t* d, std::size_t n,
                                            std::uint8_t threshold, std::uint16_t* counts) {
  countAboveLoop(d, n, threshold, counts);
}
[[gnu::target("avx512f,avx512bw")]] void differenceAvx512(const std::uint8_t* current,
                                                          std::uint8_t* previous, std::uint8_t* d,
                                                          std::size_t n) {
  differenceLoop(current, previous, d, n);
}
[[gnu::target("avx512f,avx512bw")]] void countAboveAvx512(const std::uint8_t* d, std::size_t n,
                                                          std::uint8_t threshold,
                                                          std::uint16_t* counts) {
  countAboveLoop(d, n, threshold, counts);
}

// Intrinsics here: psadbw has no portable spelling, and GCC does not turn a byte-sum loop of
// a few dozen pixels into it. The portable level keeps the plain loop.
// NOLINTBEGIN(portability-simd-intrinsics)

// 32 bytes of 0xFF then 32 of 0: loaded at 32 − n, the mask of the first n bytes of 32.
alignas(64) constexpr std::uint8_t kPrefixMask[64] = {
    0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,
    0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};

// A footprint is a few to a few dozen pixels: byte sums by psadbw, 32 at a time, the last
// partial 32 masked when that many bytes can be read (otherwise added one by one). Integer
// sums: the same result as the loop, whatever the order.
[[gnu::target("avx2")]] std::uint32_t pairSumAvx2(const std::uint8_t* above,
                                                  const std::uint8_t* below, std::size_t n,
                                                  std::size_t readable) {
  const __m256i zero = _mm256_setzero_si256();
  __m256i acc = zero;
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(above + i));
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(below + i));
    acc += _mm256_sad_epu8(a, zero) + _mm256_sad_epu8(b, zero);  // 64-bit lanes
  }
  std::uint32_t tail = 0;
  const std::size_t rest = n - i;
  if (rest > 0 && readable - i >= 32) {
    const __m256i mask =
        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kPrefixMask + 32 - rest));
    const __m256i a =
        _mm256_and_si256(mask, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(above + i)));
    const __m256i b =
        _mm256_and_si256(mask, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(below + i)));
    acc += _mm256_sad_epu8(a, zero) + _mm256_sad_epu8(b, zero);  // 64-bit lanes
  } else if (rest > 0) {
    tail = pairSumLoop(above + i, below + i, rest);
  }
  const __m128i half = _mm256_castsi256_si128(acc) + _mm256_extracti128_si256(acc, 1);
  const __m128i total = half + _mm_unpackhi_epi64(half, half);
  return static_cast<std::uint32_t>(_mm_cvtsi128_si64(total)) + tail;
}

// flatten: the pair sum is inlined here, in the AVX2 context (the loop template could not).
[[gnu::target("avx2"), gnu::flatten]] void footprintMeansAvx2(
    const FootprintCells& footprints, const std::uint8_t* frame, std::ptrdiff_t stride_bytes,
    int width, const float* reciprocal, std::uint8_t* outside, std::uint8_t* out) {
  footprintMeansLoop<pairSumAvx2>(footprints, frame, stride_bytes, width, reciprocal, outside, out);
}
// NOLINTEND(portability-simd-intrinsics)
#endif

constexpr DifferenceKernels kPortable{differencePortable, countAbovePortable, pairSumPortable,
                                      footprintMeansPortable};
#if defined(__x86_64__)
constexpr DifferenceKernels kAvx2{differenceAvx2, countAboveAvx2, pairSumAvx2, footprintMeansAvx2};
// psadbw at 256 bits suffices for footprints of a few dozen pixels.
constexpr DifferenceKernels kAvx512{differenceAvx512, countAboveAvx512, pairSumAvx2,
                                    footprintMeansAvx2};
#endif

struct CpuLevels {
  bool avx2 = false;
  bool avx512 = false;
};

CpuLevels probe() {
  CpuLevels levels;
#if defined(__x86_64__)
  __builtin_cpu_init();
  levels.avx2 = __builtin_cpu_supports("avx2");
  levels.avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw");
#endif
  return levels;
}

const CpuLevels& cpuLevels() {
  static const CpuLevels levels = probe();
  return levels;
}

}  // namespace

const char* toString(SimdLevel level) {
  switch (level) {
    case SimdLevel::kPortable:
      return "portable";
    case SimdLevel::kAvx2:
      return "avx2";
    case SimdLevel::kAvx512:
      return "avx512";
  }
  return "?";
}

std::optional<SimdLevel> simdLevelFromString(std::string_view name) {
  for (const SimdLevel level : {SimdLevel::kPortable, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    if (name == toString(level)) {
      return level;
    }
  }
  return std::nullopt;
}

bool simdLevelSupported(SimdLevel level) {
  switch (level) {
    case SimdLevel::kPortable:
      return true;
    case SimdLevel::kAvx2:
      return cpuLevels().avx2;
    case SimdLevel::kAvx512:
      return cpuLevels().avx512;
  }
  return false;
}

SimdLevel defaultSimdLevel() {
  return simdLevelSupported(SimdLevel::kAvx2) ? SimdLevel::kAvx2 : SimdLevel::kPortable;
}

const DifferenceKernels& differenceKernels(SimdLevel level) {
#if defined(__x86_64__)
  if (level == SimdLevel::kAvx512 && cpuLevels().avx512) {
    return kAvx512;
  }
  if (level == SimdLevel::kAvx2 && cpuLevels().avx2) {
    return kAvx2;
  }
#endif
  (void)level;
  return kPortable;
}

}  // namespace divsnav::core
