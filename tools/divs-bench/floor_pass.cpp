// The forms of the floor — one |a − b| pass into a 256-bin histogram — that divs-bench tries,
// each written as fast as it can be in its form; the benchmark keeps the fastest as "Floor".
//
// A histogram of 8-bit levels is bound by its increments: a load and a store of a counter per
// pixel, serialised when consecutive pixels hit the same counter (a camera's |a − b| is mostly
// a few small levels). The forms differ in how the levels reach the increments:
//  - Fused<K>: one scalar loop, |a − b| per pixel straight into K interleaved sub-histograms.
//  - Row<K>: a vector |a − b| of a chunk into an L1-resident buffer, then its bytes into K
//    sub-histograms (the vector pass is nearly free; the bytes are loaded again).
//  - Word<K>: as Row, but the buffer is read 8 bytes at a time and the levels taken by shifts,
//    one load per 8 pixels instead of 8.
//  - Word8Avx2 / Word8Avx512: Word8 with its vector pass compiled for AVX2 / AVX-512BW, where
//    the CPU has them (chosen at run time).
//  - …Prefetch: the same, asking the cache for the next chunk of both frames while this one
//    is histogrammed (the frames come from memory; the hardware prefetcher alone lets the
//    vector pass stall at each new line).
#include "floor_pass.h"

#include <cstring>

namespace divsnav::bench {
namespace {

constexpr std::size_t kChunk = 2048;  // bytes of |a − b| per buffer fill (L1-resident)

template <int K>
void sumInto(const std::uint32_t (*sub)[256], std::uint32_t* histogram) {
  for (int v = 0; v < 256; ++v) {
    std::uint32_t sum = 0;
    for (int k = 0; k < K; ++k) {
      sum += sub[k][v];
    }
    histogram[v] += sum;
  }
}

template <int K>
void fused(const std::uint8_t* a, const std::uint8_t* b, std::size_t pixels,
           std::uint32_t* histogram) {
  alignas(64) std::uint32_t sub[K][256] = {};
  std::size_t i = 0;
  for (; i + K <= pixels; i += K) {
    for (int k = 0; k < K; ++k) {
      const std::uint8_t x = a[i + k];
      const std::uint8_t y = b[i + k];
      ++sub[k][x > y ? x - y : y - x];
    }
  }
  for (; i < pixels; ++i) {
    ++sub[0][a[i] > b[i] ? a[i] - b[i] : b[i] - a[i]];
  }
  sumInto<K>(sub, histogram);
}

// |a − b| of n bytes: a plain loop the compiler vectorises (for the target it is inlined into).
[[gnu::always_inline]] inline void absDiff(const std::uint8_t* __restrict a,
                                           const std::uint8_t* __restrict b,
                                           std::uint8_t* __restrict d, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    d[i] = static_cast<std::uint8_t>(a[i] > b[i] ? a[i] - b[i] : b[i] - a[i]);
  }
}

template <int K>
inline void scatterBytes(const std::uint8_t* d, std::size_t n, std::uint32_t (*sub)[256]) {
  std::size_t i = 0;
  for (; i + K <= n; i += K) {
    for (int k = 0; k < K; ++k) {
      ++sub[k][d[i + k]];
    }
  }
  for (; i < n; ++i) {
    ++sub[0][d[i]];
  }
}

// Eight levels from each 8-byte word: byte k of the word goes to sub-histogram k % K.
template <int K>
inline void scatterWords(const std::uint8_t* d, std::size_t n, std::uint32_t (*sub)[256]) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, d + i, 8);
    for (int k = 0; k < 8; ++k) {
      ++sub[k % K][(w >> (8 * k)) & 0xFF];
    }
  }
  for (; i < n; ++i) {
    ++sub[0][d[i]];
  }
}

// Inlined into each caller (always_inline), so that its |a − b| pass is compiled for the
// caller's target: the baseline forms below, and Word8Avx2 / Word8Avx512.
template <int K, bool kWords, bool kPrefetch = false>
[[gnu::always_inline]] inline void chunked(const std::uint8_t* a, const std::uint8_t* b,
                                           std::size_t pixels, std::uint32_t* histogram) {
  alignas(64) std::uint32_t sub[K][256] = {};
  alignas(64) std::uint8_t d[kChunk];
  for (std::size_t i = 0; i < pixels; i += kChunk) {
    const std::size_t n = pixels - i < kChunk ? pixels - i : kChunk;
    if constexpr (kPrefetch) {
      for (std::size_t p = i + kChunk; p < i + 2 * kChunk && p < pixels; p += 64) {
        __builtin_prefetch(a + p);
        __builtin_prefetch(b + p);
      }
    }
    absDiff(a + i, b + i, d, n);
    if constexpr (kWords) {
      scatterWords<K>(d, n, sub);
    } else {
      scatterBytes<K>(d, n, sub);
    }
  }
  sumInto<K>(sub, histogram);
}

#if defined(__x86_64__)
__attribute__((target("avx2"))) void word8Avx2(const std::uint8_t* a, const std::uint8_t* b,
                                               std::size_t pixels, std::uint32_t* histogram) {
  chunked<8, true>(a, b, pixels, histogram);
}

__attribute__((target("avx2"))) void word8Avx2Prefetch(const std::uint8_t* a, const std::uint8_t* b,
                                                       std::size_t pixels,
                                                       std::uint32_t* histogram) {
  chunked<8, true, true>(a, b, pixels, histogram);
}

__attribute__((target("avx512f,avx512bw"))) void word8Avx512(const std::uint8_t* a,
                                                             const std::uint8_t* b,
                                                             std::size_t pixels,
                                                             std::uint32_t* histogram) {
  chunked<8, true>(a, b, pixels, histogram);
}
#endif

FloorFormInfo g_forms[] = {
    {"Fused4", fused<4>},
    {"Fused8", fused<8>},
    {"Row4", chunked<4, false>},
    {"Row8", chunked<8, false>},
    {"Word4", chunked<4, true>},
    {"Word8", chunked<8, true>},
#if defined(__x86_64__)
    {"Word8Prefetch", chunked<8, true, true>},
    {"Word8Avx2", nullptr},
    {"Word8Avx512", nullptr},
    {"Word8Avx2Prefetch", nullptr},
#endif
};

}  // namespace

const FloorFormInfo* floorForms(std::size_t& count) {
#if defined(__x86_64__)
  __builtin_cpu_init();
  g_forms[7].form = __builtin_cpu_supports("avx2") ? word8Avx2 : nullptr;
  g_forms[8].form = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw")
                        ? word8Avx512
                        : nullptr;
  g_forms[9].form = __builtin_cpu_supports("avx2") ? word8Avx2Prefetch : nullptr;
#endif
  count = sizeof(g_forms) / sizeof(g_forms[0]);
  return g_forms;
}

}  // namespace divsnav::bench
