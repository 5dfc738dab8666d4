// The per-pixel kernels, written once as plain loops and compiled once per SimdLevel: GCC
// vectorises them for the baseline (SSE2 on x86-64, NEON on aarch64) and, through the target
// attribute, for AVX2 and AVX-512BW. The level is chosen at run time (defaultSimdLevel()), so a
// binary built for the baseline still uses the wider units where the CPU has them. No
// intrinsics: the loops say what is computed, the compiler picks the instructions, and every
// level's result is the same by construction (and tested: tests/core/test_divs_stream.cpp).
#include "difference_kernels.h"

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
#endif

constexpr DifferenceKernels kPortable{differencePortable, countAbovePortable};
#if defined(__x86_64__)
constexpr DifferenceKernels kAvx2{differenceAvx2, countAboveAvx2};
constexpr DifferenceKernels kAvx512{differenceAvx512, countAboveAvx512};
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
