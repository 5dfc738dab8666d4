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

#include <algorithm>
#include <limits>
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

// A block of columns is counted over up to 255 rows at a time in 8-bit counters (a compare
// and a byte add per pixel, 32 or 64 a vector), then added to the 16-bit counts: half the
// work of widening every row's comparison to 16 bits.
constexpr std::size_t kCountColumns = 256;
constexpr std::size_t kCountRows = 255;
[[gnu::always_inline]] inline void countAboveLoop(const std::uint8_t* __restrict d,
                                                  std::size_t width, std::size_t rows,
                                                  std::uint8_t threshold,
                                                  std::uint16_t* __restrict counts) {
  alignas(64) std::uint8_t block[kCountColumns];
  for (std::size_t c0 = 0; c0 < width; c0 += kCountColumns) {
    const std::size_t n = std::min(kCountColumns, width - c0);
    for (std::size_t r0 = 0; r0 < rows; r0 += kCountRows) {
      const std::size_t r1 = std::min(rows, r0 + kCountRows);
      for (std::size_t c = 0; c < n; ++c) {
        block[c] = 0;
      }
      for (std::size_t r = r0; r < r1; ++r) {
        const std::uint8_t* __restrict row = d + r * width + c0;
        for (std::size_t c = 0; c < n; ++c) {
          block[c] = static_cast<std::uint8_t>(block[c] + (row[c] > threshold ? 1 : 0));
        }
      }
      for (std::size_t c = 0; c < n; ++c) {
        counts[c0 + c] = static_cast<std::uint16_t>(counts[c0 + c] + block[c]);
      }
    }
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

// A cell's value from the sum over its footprint of \a columns columns on two rows: the mean
// as a multiplication (an integer division per cell would cost more than the rest of the
// pass), rounded, at most 255.
[[gnu::always_inline]] inline std::uint8_t footprintMean(std::uint32_t sum, int columns,
                                                         const float* reciprocal) {
  const float mean = static_cast<float>(sum) * reciprocal[2 * static_cast<std::ptrdiff_t>(columns)];
  return static_cast<std::uint8_t>(mean + 0.5F < 255.0F ? mean + 0.5F : 255.0F);
}

// One cell of the footprint pass: a footprint row < 0 marks it outside; a cell outside since
// the time zero keeps its value; any other takes the mean of \a sum(row, begin, end), its
// footprint's sum (the level's way of summing).
template <typename Sum>
[[gnu::always_inline]] inline void footprintCell(std::size_t i, const FootprintCells& footprints,
                                                 const float* reciprocal, std::uint8_t* outside,
                                                 std::uint8_t* out, Sum&& sum) {
  const int row = footprints.row[i];
  if (row < 0) {
    outside[i] = 1;
  }
  if (outside[i] != 0) {
    return;
  }
  const int begin = footprints.begin[i];
  const int end = footprints.end[i];
  out[i] = footprintMean(sum(row, begin, end), end - begin, reciprocal);
}

// The portable level's footprint loop: direct sums, each footprint's bytes read and added.
[[gnu::always_inline]] inline void footprintMeansLoop(const FootprintCells& footprints,
                                                      const std::uint8_t* frame,
                                                      std::ptrdiff_t stride_bytes,
                                                      const float* reciprocal,
                                                      std::uint8_t* outside, std::uint8_t* out) {
  for (std::size_t i = 0; i < footprints.cells; ++i) {
    footprintCell(i, footprints, reciprocal, outside, out, [&](int row, int begin, int end) {
      const std::uint8_t* below = frame + row * stride_bytes + begin;
      return pairSumLoop(below - stride_bytes, below, static_cast<std::size_t>(end - begin));
    });
  }
}

// The portable level sums every footprint directly: a running sum is a serial chain the
// compiler cannot vectorise, and scalar prefix sums cost more than the direct sums they save.
void footprintMeansPortable(const FootprintCells& footprints, const FootprintPrefix& /*scratch*/,
                            const std::uint8_t* frame, std::ptrdiff_t stride_bytes, int /*width*/,
                            const float* reciprocal, std::uint8_t* outside, std::uint8_t* out) {
  footprintMeansLoop(footprints, frame, stride_bytes, reciprocal, outside, out);
}

void differencePortable(const std::uint8_t* current, std::uint8_t* previous, std::uint8_t* d,
                        std::size_t n) {
  differenceLoop(current, previous, d, n);
}
void countAbovePortable(const std::uint8_t* d, std::size_t width, std::size_t rows,
                        std::uint8_t threshold, std::uint16_t* counts) {
  countAboveLoop(d, width, rows, threshold, counts);
}

#if defined(__x86_64__)
[[gnu::target("avx2")]] void differenceAvx2(const std::uint8_t* current, std::uint8_t* previous,
                                            std::uint8_t* d, std::size_t n) {
  differenceLoop(current, previous, d, n);
}
[[gnu::target("avx2")]] void countAboveAvx2(const std::uint8_t* d, std::size_t width,
                                            std::size_t rows, std::uint8_t threshold,
                                            std::uint16_t* counts) {
  countAboveLoop(d, width, rows, threshold, counts);
}
[[gnu::target("avx512f,avx512bw")]] void differenceAvx512(const std::uint8_t* current,
                                                          std::uint8_t* previous, std::uint8_t* d,
                                                          std::size_t n) {
  differenceLoop(current, previous, d, n);
}
[[gnu::target("avx512f,avx512bw")]] void countAboveAvx512(const std::uint8_t* d, std::size_t width,
                                                          std::size_t rows, std::uint8_t threshold,
                                                          std::uint16_t* counts) {
  countAboveLoop(d, width, rows, threshold, counts);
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

// Lane-wise arithmetic through GCC's vector types (the compiler picks vpaddw, vpminsd, …;
// clang-tidy cannot place its portability diagnostic on the intrinsics that spell them, so no
// NOLINT can silence it).
using U16x16 = std::uint16_t __attribute__((vector_size(32)));
using U32x8 = std::uint32_t __attribute__((vector_size(32)));
using F32x8 = float __attribute__((vector_size(32)));
[[gnu::target("avx2"), gnu::always_inline]] inline __m256i add16(__m256i a, __m256i b) {
  return __builtin_bit_cast(__m256i, __builtin_bit_cast(U16x16, a) + __builtin_bit_cast(U16x16, b));
}
// Modulo 2³² (unsigned lanes: the gathered running sums' upper halves are arbitrary).
[[gnu::target("avx2"), gnu::always_inline]] inline __m256i add32(__m256i a, __m256i b) {
  return __builtin_bit_cast(__m256i, __builtin_bit_cast(U32x8, a) + __builtin_bit_cast(U32x8, b));
}
[[gnu::target("avx2"), gnu::always_inline]] inline __m256i sub32(__m256i a, __m256i b) {
  return __builtin_bit_cast(__m256i, __builtin_bit_cast(U32x8, a) - __builtin_bit_cast(U32x8, b));
}
// Running sums of two image rows over columns [begin, end), 16 columns at a time:
// prefix[u] = Σ_{begin≤c<u} (above[c] + below[c]) modulo 2¹⁶ for begin ≤ u ≤ end (and, where
// the last 16 pass end, beyond it up to at most width). A scan within each 128-bit lane by
// three shifted adds, the low lane's total added to the high lane, then the total of the
// columns before.
//
// The frame comes from memory (a camera's DMA'd buffer), and the hardware prefetcher starts
// late on a new pair of 640-byte rows: the four rows after \a below (the next two pairs the
// grid's rows use, nearer the robot) are prefetched while this pair is summed.
[[gnu::target("avx2")]] void pairPrefixAvx2(const std::uint8_t* above, const std::uint8_t* below,
                                            std::ptrdiff_t stride_bytes, int begin, int end,
                                            int width, int rows_after, std::uint16_t* prefix) {
  // Within each 128-bit lane: byte pairs 14–15 (element 7) everywhere; 6–7 (element 3).
  const __m256i element7 =
      _mm256_setr_epi8(14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14,
                       15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15, 14, 15);
  const __m256i element3 = _mm256_setr_epi8(6, 7, 6, 7, 6, 7, 6, 7, 6, 7, 6, 7, 6, 7, 6, 7, 6, 7, 6,
                                            7, 6, 7, 6, 7, 6, 7, 6, 7, 6, 7, 6, 7);
  prefix[begin] = 0;
  __m256i carry = _mm256_setzero_si256();  // the sum of every column before, in each element
  int i = begin;
  for (; i < end && i + 16 <= width; i += 16) {
    if (((i - begin) & 63) == 0) {
      for (int ahead = 1; ahead <= 4 && ahead <= rows_after; ++ahead) {
        _mm_prefetch(reinterpret_cast<const char*>(below + ahead * stride_bytes + i), _MM_HINT_T0);
      }
    }
    __m256i x =
        add16(_mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(above + i))),
              _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(below + i))));
    x = add16(x, _mm256_slli_si256(x, 2));
    x = add16(x, _mm256_slli_si256(x, 4));
    x = add16(x, _mm256_slli_si256(x, 8));
    // High lane += the low lane's total (0x08: low half zero, high half the low lane).
    x = add16(x, _mm256_shuffle_epi8(_mm256_permute2x128_si256(x, x, 0x08), element7));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(prefix + 1 + i), add16(x, carry));
    // The block's total (element 15) is broadcast from the block alone, so that the chain from
    // one block to the next is a single add.
    carry = add16(carry, _mm256_shuffle_epi8(_mm256_permute4x64_epi64(x, 0xFF), element3));
  }
  std::uint16_t sum = prefix[i];
  for (; i < end; ++i) {
    sum = static_cast<std::uint16_t>(sum + above[i] + below[i]);
    prefix[i + 1] = sum;
  }
}

// The widest footprint a 16-bit running sum adds exactly: 2 · 255 · 128 < 2¹⁶.
constexpr int kMaxPrefixFootprint = 128;

// 8 32-bit lanes as 8 bytes in lane order: values 0 … 255 (kMask false) or masks 0 / −1,
// which become 0x00 / 0xFF (kMask true; an unsigned pack would saturate −1 to 0).
template <bool kMask>
[[gnu::target("avx2"), gnu::always_inline]] inline std::uint64_t laneBytes(__m256i x) {
  const __m256i words = _mm256_packs_epi32(x, x);  // per 128-bit lane: its 4 words twice
  const __m256i bytes =
      kMask ? _mm256_packs_epi16(words, words) : _mm256_packus_epi16(words, words);
  const auto low = static_cast<std::uint32_t>(_mm256_cvtsi256_si32(bytes));
  const auto high = static_cast<std::uint32_t>(_mm256_extract_epi32(bytes, 4));
  return low | (static_cast<std::uint64_t>(high) << 32);
}

// The running sums, by \a kPairPrefix, of every slot with a span (FootprintPrefix) whose
// lower image row is after \a done_row and at most \a last_row; done_row becomes last_row
// when that is later. Called before each grid row's cells with the row's last footprint row,
// so that a slot's sums are made just before the cells that read them, while they are in the
// first-level cache (all slots first, then all cells, read them back from the second).
using PairPrefix = void (*)(const std::uint8_t* above, const std::uint8_t* below,
                            std::ptrdiff_t stride_bytes, int begin, int end, int width,
                            int rows_after, std::uint16_t* prefix);
template <PairPrefix kPairPrefix>
[[gnu::always_inline]] inline void pairPrefixesThrough(int last_row, int& done_row,
                                                       const FootprintPrefix& scratch,
                                                       const std::uint8_t* frame,
                                                       std::ptrdiff_t stride_bytes, int width) {
  for (; done_row < last_row; ++done_row) {
    const int v = done_row + 1;
    const int s = v - scratch.first_row - 1;
    const int begin = scratch.span_begin[s];
    const int end = scratch.span_end[s];
    if (begin < end) {
      const std::uint8_t* below = frame + v * stride_bytes;
      kPairPrefix(below - stride_bytes, below, stride_bytes, begin, end, width,
                  scratch.height - 1 - v,
                  scratch.prefix + static_cast<std::size_t>(s) * scratch.pitch);
    }
  }
}

// One cell the scalar way (the tail of the cells, and footprints wider than running sums add
// exactly): the pair's running sums if they fit, else a direct sum.
[[gnu::target("avx2"), gnu::always_inline]] inline void footprintCellAvx2(
    std::size_t i, const FootprintCells& footprints, const FootprintPrefix& scratch,
    const std::uint8_t* frame, std::ptrdiff_t stride_bytes, int width, const float* reciprocal,
    std::uint8_t* outside, std::uint8_t* out) {
  footprintCell(i, footprints, reciprocal, outside, out, [&](int row, int begin, int end) {
    const std::uint8_t* below = frame + row * stride_bytes;
    if (end - begin > kMaxPrefixFootprint) {
      return pairSumAvx2(below - stride_bytes + begin, below + begin,
                         static_cast<std::size_t>(end - begin),
                         static_cast<std::size_t>(width - begin));
    }
    const std::uint16_t* prefix =
        scratch.prefix + static_cast<std::size_t>(row - scratch.first_row - 1) * scratch.pitch;
    return static_cast<std::uint32_t>(static_cast<std::uint16_t>(prefix[end] - prefix[begin]));
  });
}

// The cells first + k for every bit k set in \a bits, the scalar way (footprints too wide for
// the running sums).
[[gnu::target("avx2"), gnu::always_inline]] inline void footprintCellsAvx2(
    unsigned bits, std::size_t first, const FootprintCells& footprints,
    const FootprintPrefix& scratch, const std::uint8_t* frame, std::ptrdiff_t stride_bytes,
    int width, const float* reciprocal, std::uint8_t* outside, std::uint8_t* out) {
  while (bits != 0) {
    const auto k = static_cast<std::size_t>(__builtin_ctz(bits));
    bits &= bits - 1;
    footprintCellAvx2(first + k, footprints, scratch, frame, stride_bytes, width, reciprocal,
                      outside, out);
  }
}

// Footprint sums as differences of running sums of their two rows, made once a frame for each
// pair of rows a footprint uses (a grid row's cells share one pair, or a few when the robot is
// yawed) across the columns the footprints on it span, each just before the first grid row
// whose cells read it (pairPrefixesThrough()); then a grid row's cells 8 at a time:
// their two running sums and their reciprocal gathered, the mean in the same float operations as
// footprintMean(). A footprint wider than 16-bit running sums add exactly (rare: few, wide bins) is
// summed directly. Integer sums and the same float operations either way, so the grid is the
// portable level's to the bit. flatten: the running and direct sums are inlined here, in the AVX2
// context.
[[gnu::target("avx2"), gnu::flatten]] void footprintMeansAvx2(
    const FootprintCells& footprints, const FootprintPrefix& scratch, const std::uint8_t* frame,
    std::ptrdiff_t stride_bytes, int width, const float* reciprocal, std::uint8_t* outside,
    std::uint8_t* out) {
  const std::size_t cells = footprints.cells;
  const __m256i first_slot_row = _mm256_set1_epi32(scratch.first_row + 1);
  const __m256i pitch = _mm256_set1_epi32(static_cast<int>(scratch.pitch));
  const __m256i widest = _mm256_set1_epi32(kMaxPrefixFootprint);
  const __m256i low16 = _mm256_set1_epi32(0xFFFF);
  const __m256i minus_one = _mm256_set1_epi32(-1);
  const F32x8 half = {0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F, 0.5F};
  const F32x8 most = {255.0F, 255.0F, 255.0F, 255.0F, 255.0F, 255.0F, 255.0F, 255.0F};
  // The running sums are read as 32-bit words at 16-bit positions (the pitch leaves room for
  // the upper half of the last).
  const auto* prefix_words = reinterpret_cast<const int*>(scratch.prefix);
  int done_row = scratch.first_row;  // the slots of rows up to here have their running sums
  for (std::size_t grid_row = 0, i = 0; i < cells; ++grid_row) {
    const std::size_t row_end = std::min(cells, i + footprints.cells_per_row);
    pairPrefixesThrough<pairPrefixAvx2>(scratch.row_last[grid_row], done_row, scratch, frame,
                                        stride_bytes, width);
    for (; i + 8 <= row_end; i += 8) {
      const __m256i row = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(footprints.row + i));
      const __m256i begin =
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(footprints.begin + i));
      const __m256i end = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(footprints.end + i));
      std::uint64_t outside_bytes = 0;
      __builtin_memcpy(&outside_bytes, outside + i, 8);
      // A cell is outside when its row is −1 now or its flag is set; the rest are summed here
      // unless too wide.
      const __m256i was_outside = _mm256_cmpgt_epi32(
          _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(static_cast<long long>(outside_bytes))),
          _mm256_setzero_si256());
      const __m256i is_outside =
          _mm256_or_si256(was_outside, _mm256_cmpgt_epi32(_mm256_setzero_si256(), row));
      const __m256i columns = sub32(end, begin);
      const __m256i wide = _mm256_cmpgt_epi32(columns, widest);
      const __m256i summed = _mm256_andnot_si256(_mm256_or_si256(is_outside, wide), minus_one);
      // Lanes not summed read position 0 (a valid address) and are discarded below.
      const __m256i base =
          _mm256_and_si256(summed, _mm256_mullo_epi32(sub32(row, first_slot_row), pitch));
      const __m256i at_end = _mm256_and_si256(summed, add32(base, end));
      const __m256i at_begin = _mm256_and_si256(summed, add32(base, begin));
      const __m256i sum_end = _mm256_i32gather_epi32(prefix_words, at_end, 2);
      const __m256i sum_begin = _mm256_i32gather_epi32(prefix_words, at_begin, 2);
      const __m256i sum = _mm256_and_si256(sub32(sum_end, sum_begin), low16);
      const __m256i reciprocal_at = _mm256_and_si256(summed, add32(columns, columns));
      const __m256 scale = _mm256_i32gather_ps(reciprocal, reciprocal_at, 4);
      // footprintMean()'s operations: one rounding each, then x < 255 ? x : 255.
      const F32x8 rounded =
          __builtin_bit_cast(F32x8, _mm256_cvtepi32_ps(sum)) * __builtin_bit_cast(F32x8, scale) +
          half;
      const __m256i value =
          _mm256_cvttps_epi32(__builtin_bit_cast(__m256, rounded < most ? rounded : most));
      // The cells summed here take their value, an outside cell is marked (and keeps its
      // value), 8 bytes at a time; a too-wide footprint is summed on its own below.
      const std::uint64_t summed_mask = laneBytes<true>(summed);
      std::uint64_t values = laneBytes<false>(value);
      std::uint64_t old_values = 0;
      __builtin_memcpy(&old_values, out + i, 8);
      values = (values & summed_mask) | (old_values & ~summed_mask);
      __builtin_memcpy(out + i, &values, 8);
      const std::uint64_t outside_now = laneBytes<true>(is_outside) & 0x0101010101010101ULL;
      __builtin_memcpy(outside + i, &outside_now, 8);
      footprintCellsAvx2(
          static_cast<unsigned>(
              _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_andnot_si256(is_outside, wide)))),
          i, footprints, scratch, frame, stride_bytes, width, reciprocal, outside, out);
    }
    for (; i < row_end; ++i) {
      footprintCellAvx2(i, footprints, scratch, frame, stride_bytes, width, reciprocal, outside,
                        out);
    }
  }
}

// The AVX-512 level's footprint pass: the same sums and float operations as the AVX2 level's,
// 32 columns a step in the running sums and 16 cells a step in the means (masked stores, so
// a cell that keeps its value is not written at all).
using U16x32 = std::uint16_t __attribute__((vector_size(64)));
using U32x16 = std::uint32_t __attribute__((vector_size(64)));
using I32x16 = std::int32_t __attribute__((vector_size(64)));
using F32x16 = float __attribute__((vector_size(64)));
#define DIVSNAV_AVX512 gnu::target("avx512f,avx512bw,avx512vl,avx512dq")
[[DIVSNAV_AVX512, gnu::always_inline]] inline __m512i add16x32(__m512i a, __m512i b) {
  return __builtin_bit_cast(__m512i, __builtin_bit_cast(U16x32, a) + __builtin_bit_cast(U16x32, b));
}
[[DIVSNAV_AVX512, gnu::always_inline]] inline __m512i add32x16(__m512i a, __m512i b) {
  return __builtin_bit_cast(__m512i, __builtin_bit_cast(U32x16, a) + __builtin_bit_cast(U32x16, b));
}
[[DIVSNAV_AVX512, gnu::always_inline]] inline __m512i sub32x16(__m512i a, __m512i b) {
  return __builtin_bit_cast(__m512i, __builtin_bit_cast(U32x16, a) - __builtin_bit_cast(U32x16, b));
}

// pairPrefixAvx2()'s running sums, 32 columns at a time: the scan within each 128-bit lane by
// three shifted adds, then the totals of the lanes before (a scan over the four lanes' totals,
// shifted up one lane), then the total of the columns before.
[[DIVSNAV_AVX512]] void pairPrefixAvx512(const std::uint8_t* above, const std::uint8_t* below,
                                         std::ptrdiff_t stride_bytes, int begin, int end, int width,
                                         int rows_after, std::uint16_t* prefix) {
  const __m512i element7 = _mm512_set1_epi16(0x0F0E);  // bytes 14, 15 of each lane, repeated
  const __m512i element31 = _mm512_set1_epi16(31);     // the last of 32 words
  prefix[begin] = 0;
  __m512i carry = _mm512_setzero_si512();  // the sum of every column before, in each element
  int i = begin;
  for (; i < end && i + 32 <= width; i += 32) {
    if (((i - begin) & 63) == 0) {
      for (int ahead = 1; ahead <= 4 && ahead <= rows_after; ++ahead) {
        _mm_prefetch(reinterpret_cast<const char*>(below + ahead * stride_bytes + i), _MM_HINT_T0);
      }
    }
    __m512i x = add16x32(
        _mm512_cvtepu8_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(above + i))),
        _mm512_cvtepu8_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(below + i))));
    x = add16x32(x, _mm512_bslli_epi128(x, 2));
    x = add16x32(x, _mm512_bslli_epi128(x, 4));
    x = add16x32(x, _mm512_bslli_epi128(x, 8));
    // Each lane's total in all its words, moved up one lane (lane 0: zero), then scanned over
    // the lanes: lane k gets the totals of lanes 0 … k − 1.
    const __m512i totals = _mm512_shuffle_epi8(x, element7);
    // (The zero-masked forms, here and below: GCC 12's unmasked ones read an undefined vector,
    // which -Wmaybe-uninitialized reports.)
    __m512i before = _mm512_maskz_alignr_epi64(0xFC, totals, totals, 6);
    before = add16x32(before, _mm512_maskz_alignr_epi64(0xFC, before, before, 6));
    before = add16x32(before, _mm512_maskz_alignr_epi64(0xF0, before, before, 4));
    x = add16x32(x, before);
    _mm512_storeu_si512(prefix + 1 + i, add16x32(x, carry));
    carry = add16x32(carry, _mm512_permutexvar_epi16(element31, x));
  }
  std::uint16_t sum = prefix[i];
  for (; i < end; ++i) {
    sum = static_cast<std::uint16_t>(sum + above[i] + below[i]);
    prefix[i + 1] = sum;
  }
}

// footprintMeansAvx2() 16 cells at a time. The reciprocal of a footprint's pixel count is
// divided out (1 / n, correctly rounded: the table's value to the bit) rather than gathered.
[[DIVSNAV_AVX512]] void footprintMeansAvx512(const FootprintCells& footprints,
                                             const FootprintPrefix& scratch,
                                             const std::uint8_t* frame, std::ptrdiff_t stride_bytes,
                                             int width, const float* reciprocal,
                                             std::uint8_t* outside, std::uint8_t* out) {
  const std::size_t cells = footprints.cells;
  const I32x16 first_slot_row = I32x16{} + (scratch.first_row + 1);
  const I32x16 pitch = I32x16{} + static_cast<int>(scratch.pitch);
  const __m512i widest = _mm512_set1_epi32(kMaxPrefixFootprint);
  const U32x16 low16 = U32x16{} + 0xFFFFU;
  const F32x16 one = F32x16{} + 1.0F;
  const F32x16 half = F32x16{} + 0.5F;
  const F32x16 most = F32x16{} + 255.0F;
  const auto* prefix_words = reinterpret_cast<const int*>(scratch.prefix);
  int done_row = scratch.first_row;  // the slots of rows up to here have their running sums
  for (std::size_t grid_row = 0, i = 0; i < cells; ++grid_row) {
    const std::size_t row_end = std::min(cells, i + footprints.cells_per_row);
    pairPrefixesThrough<pairPrefixAvx512>(scratch.row_last[grid_row], done_row, scratch, frame,
                                          stride_bytes, width);
    for (; i + 16 <= row_end; i += 16) {
      const __m512i row = _mm512_loadu_si512(footprints.row + i);
      const __m512i begin = _mm512_loadu_si512(footprints.begin + i);
      const __m512i end = _mm512_loadu_si512(footprints.end + i);
      const __m128i outside_bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(outside + i));
      const __mmask16 is_outside = _mm_test_epi8_mask(outside_bytes, outside_bytes) |
                                   _mm512_cmplt_epi32_mask(row, _mm512_setzero_si512());
      const __m512i columns = sub32x16(end, begin);
      const __mmask16 wide = _mm512_cmpgt_epi32_mask(columns, widest);
      const auto summed = static_cast<__mmask16>(~(is_outside | wide));
      const __m512i base =
          __builtin_bit_cast(__m512i, (__builtin_bit_cast(I32x16, row) - first_slot_row) * pitch);
      const __m512i sum_end = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), summed,
                                                          add32x16(base, end), prefix_words, 2);
      const __m512i sum_begin = _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), summed,
                                                            add32x16(base, begin), prefix_words, 2);
      const U32x16 sum = __builtin_bit_cast(U32x16, sub32x16(sum_end, sum_begin)) & low16;
      // footprintMean()'s operations: one rounding each, then x < 255 ? x : 255. Lanes not
      // summed divide by a count of their own and are not stored.
      // (Conversions as vector casts: GCC 12's unmasked conversion intrinsics read an undefined
      // vector, which -Wmaybe-uninitialized reports. The same instructions.)
      const auto count = __builtin_bit_cast(I32x16, columns);
      const F32x16 scale = one / __builtin_convertvector(count + count, F32x16);
      const F32x16 rounded =
          __builtin_convertvector(__builtin_bit_cast(I32x16, sum), F32x16) * scale + half;
      const __m512i value = __builtin_bit_cast(
          __m512i, __builtin_convertvector(rounded < most ? rounded : most, I32x16));
      _mm512_mask_cvtepi32_storeu_epi8(out + i, summed, value);
      _mm_storeu_si128(reinterpret_cast<__m128i*>(outside + i),
                       _mm_maskz_mov_epi8(is_outside, _mm_set1_epi8(1)));
      footprintCellsAvx2(static_cast<unsigned>(wide) & ~static_cast<unsigned>(is_outside), i,
                         footprints, scratch, frame, stride_bytes, width, reciprocal, outside, out);
    }
    for (; i < row_end; ++i) {
      footprintCellAvx2(i, footprints, scratch, frame, stride_bytes, width, reciprocal, outside,
                        out);
    }
  }
}
#undef DIVSNAV_AVX512
// NOLINTEND(portability-simd-intrinsics)
#endif

constexpr DifferenceKernels kPortable{differencePortable, countAbovePortable, pairSumPortable,
                                      footprintMeansPortable};
#if defined(__x86_64__)
constexpr DifferenceKernels kAvx2{differenceAvx2, countAboveAvx2, pairSumAvx2, footprintMeansAvx2};
// psadbw at 256 bits suffices for footprints of a few dozen pixels.
constexpr DifferenceKernels kAvx512{differenceAvx512, countAboveAvx512, pairSumAvx2,
                                    footprintMeansAvx512};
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
  // The AVX-512 kernels are compiled for F, BW, DQ and VL (every AVX-512 CPU since Skylake-SP
  // has all four; the Xeon Phi has F without the others).
  levels.avx512 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                  __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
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

SimdLevel widestSimdLevel() {
  return simdLevelSupported(SimdLevel::kAvx512) ? SimdLevel::kAvx512 : defaultSimdLevel();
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
