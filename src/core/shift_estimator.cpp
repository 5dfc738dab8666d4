#include "divsnav/core/shift_estimator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace divsnav::core {
namespace {
// The screen's shifted copies of the replay rows, at each SIMD level (defined below).
void shiftedCopiesPortable(const float* from, std::size_t size, float* to);
#if defined(__x86_64__)
void shiftedCopiesAvx2(const float* from, std::size_t size, float* to);
void shiftedCopiesAvx512(const float* from, std::size_t size, float* to);
#endif
}  // namespace

std::optional<std::string> ShiftEstimator::configure(int bins, int window) {
  if (bins < 2 || window < 2 || window >= bins) {
    return "WINC needs 2 <= e < d, got d = " + std::to_string(bins) +
           ", e = " + std::to_string(window);
  }
  bins_ = bins;
  window_ = window;
  teach_windows_.assign(static_cast<std::size_t>(bins - window) * static_cast<std::size_t>(window),
                        0.0);
  replay_windows_.assign(
      static_cast<std::size_t>(bins - window + 1) * static_cast<std::size_t>(window), 0.0);
  const int replay_count = bins - window + 1;
  padded_count_ = (replay_count + kCorrelationBlock - 1) / kCorrelationBlock * kCorrelationBlock;
  replay_by_element_.assign(
      static_cast<std::size_t>(padded_count_) * static_cast<std::size_t>(window), 0.0);
  // Index j − k + d − 1 for k ≥ 0 and j < padded_count_.
  shift_sums_.assign(static_cast<std::size_t>(std::max(2 * bins - 1, padded_count_ + bins - 1)),
                     0.0);
  // The screen's rows: kCorrelationBlock zero windows on either side of the replay windows.
  // (A whole number of blocks, plus one block of zeros the shifted copies read past the end.)
  screen_stride_ =
      (replay_count + 3 * kCorrelationBlock - 1) / kCorrelationBlock * kCorrelationBlock;
  screen_copy_size_ = screen_stride_ * window + kCorrelationBlock;
  // (Two more blocks of zeros: the copy shifted furthest reads a block past the end.)
  screen_by_element_.assign(
      static_cast<std::size_t>(screen_copy_size_) + std::size_t{2} * kCorrelationBlock, 0.0F);
  // kCorrelationBlock copies of those rows, copy m shifted left by m, each 64-byte aligned
  // (the slack before the first lets it start on a 64-byte boundary).
  screen_copies_.assign(
      static_cast<std::size_t>(kCorrelationBlock) * static_cast<std::size_t>(screen_copy_size_) +
          kCorrelationBlock,
      0.0F);
  // |S_float[s] − S[s]| ≤ γ_n · Σ_k,i |u_k,i · r_k+s,i| with n = e + (d − e) + 2 roundings
  // (both inputs, the product, e − 1 + d − e sums) and u = 2⁻²⁴ (Higham, Accuracy and
  // Stability of Numerical Algorithms, §3.1); by Cauchy–Schwarz the sum of |products| is at
  // most the number of window pairs, d − e, as every window has norm ≤ 1 (1 + a few double
  // roundings, hence the 1.01). The double sums' own error (u = 2⁻⁵³) is covered by the
  // 1e-9 per pair. A max over s moves by no more than the largest of its terms' errors.
  const double unit = std::ldexp(1.0, -24);
  const auto n = static_cast<double>(bins + 2);
  const auto pairs = static_cast<double>(bins - window);
  screen_error_bound_ = (n * unit / (1.0 - n * unit) * 1.01 + 1e-9) * pairs;
  return std::nullopt;
}

namespace {

// Windows first … count − 1 of normalizeWindows(), one at a time: the operations every level
// does, in this order, for each window.
void normalizeWindowsFrom(int first, const ChangeValue* vector, int count, int e, double* out) {
  for (int k = first; k < count; ++k) {
    const ChangeValue* x = vector + k;
    double* y = out + static_cast<std::ptrdiff_t>(k) * e;
    double mean = 0.0;
    double energy = 0.0;
    for (int i = 0; i < e; ++i) {
      const auto xi = static_cast<double>(x[i]);
      mean += xi;
      energy += xi * xi;
    }
    mean /= e;
    double variance = 0.0;
    for (int i = 0; i < e; ++i) {
      y[i] = static_cast<double>(x[i]) - mean;
      variance += y[i] * y[i];
    }
    // Zero variance (a constant window, e.g. all zero) correlates with nothing: NCC = 0. The
    // relative bound absorbs the rounding left by subtracting the mean of equal values.
    if (variance <= 1e-12 * energy || variance == 0.0) {
      std::fill(y, y + e, 0.0);
      continue;
    }
    const double inverse_norm = 1.0 / std::sqrt(variance);
    for (int i = 0; i < e; ++i) {
      y[i] *= inverse_norm;
    }
  }
}

#if defined(__x86_64__)
// Intrinsics for what GCC's vector extensions lack or compile lane by lane here (the square
// root, the conversion, the comparisons into a mask); the arithmetic on the vectors as such.
// NOLINTBEGIN(portability-simd-intrinsics)
// normalizeWindowsFrom()'s operations for 8 windows at a time, window k + l in lane l: the
// same IEEE operations in the same order in every lane (no contraction: -ffp-contract=off;
// the square root and divisions correctly rounded), so the same doubles to the bit. Lane l of
// the load at k + i is element k + l + i, within the vector while k + 8 ≤ count (it holds
// count + e − 1 values). Windows longer than kLongestWindow, and the last count mod 8, are
// normalised one at a time. (The zero-masked forms of the conversion and the square root:
// GCC 12's unmasked ones read an undefined vector, which -Wmaybe-uninitialized reports.)
[[gnu::target("avx512f,avx512dq,avx512vl,avx512bw")]] void normalizeWindowsAvx512(
    const ChangeValue* vector, int count, int e, double* out) {
  constexpr int kLanes = 8;
  constexpr int kLongestWindow = 16;
  const __m512d zero = _mm512_setzero_pd();
  const __m512d length = _mm512_set1_pd(static_cast<double>(e));
  const __m512d relative = _mm512_set1_pd(1e-12);
  const __m512d one = _mm512_set1_pd(1.0);
  alignas(64) double lanes[kLongestWindow * kLanes];
  int k = 0;
  for (; e <= kLongestWindow && k + kLanes <= count; k += kLanes) {
    __m512d mean = zero;
    __m512d energy = zero;
    for (int i = 0; i < e; ++i) {
      const __m512d x = _mm512_maskz_cvtps_pd(0xFF, _mm256_loadu_ps(vector + k + i));
      mean += x;
      energy += x * x;
    }
    mean /= length;
    __m512d variance = zero;
    for (int i = 0; i < e; ++i) {
      const __m512d y = _mm512_maskz_cvtps_pd(0xFF, _mm256_loadu_ps(vector + k + i)) - mean;
      variance += y * y;
    }
    const auto constant =
        static_cast<__mmask8>(_mm512_cmp_pd_mask(variance, relative * energy, _CMP_LE_OQ) |
                              _mm512_cmp_pd_mask(variance, zero, _CMP_EQ_OQ));
    const __m512d inverse_norm = one / _mm512_maskz_sqrt_pd(0xFF, variance);
    for (int i = 0; i < e; ++i) {
      const __m512d y = _mm512_maskz_cvtps_pd(0xFF, _mm256_loadu_ps(vector + k + i)) - mean;
      _mm512_store_pd(lanes + static_cast<std::ptrdiff_t>(i) * kLanes,
                      _mm512_maskz_mov_pd(static_cast<__mmask8>(~constant), y * inverse_norm));
    }
    for (int l = 0; l < kLanes; ++l) {
      for (int i = 0; i < e; ++i) {
        out[static_cast<std::ptrdiff_t>(k + l) * e + i] = lanes[i * kLanes + l];
      }
    }
  }
  normalizeWindowsFrom(k, vector, count, e, out);
}
// NOLINTEND(portability-simd-intrinsics)
#endif

}  // namespace

void ShiftEstimator::normalizeWindows(std::span<const ChangeValue> vector, int count,
                                      double* out) const {
#if defined(__x86_64__)
  if (simd_level_ == SimdLevel::kAvx512) {
    normalizeWindowsAvx512(vector.data(), count, window_, out);
    return;
  }
#endif
  normalizeWindowsFrom(0, vector.data(), count, window_, out);
}

void ShiftEstimator::estimate(std::span<const ChangeValue> teach,
                              std::span<const ChangeValue> replay, std::span<double> shift_vector) {
  setReplay(replay);
  estimateAgainstReplay(teach, shift_vector);
}

void ShiftEstimator::setReplay(std::span<const ChangeValue> replay) {
  const int e = window_;
  const int replay_count = bins_ - e + 1;  // j = 0 … d−e
  normalizeWindows(replay, replay_count, replay_windows_.data());
  const auto count = static_cast<std::size_t>(replay_count);
  const auto padded = static_cast<std::size_t>(padded_count_);
  const auto length = static_cast<std::size_t>(e);
  for (std::size_t j = 0; j < count; ++j) {
    for (std::size_t i = 0; i < length; ++i) {
      replay_by_element_[i * padded + j] = replay_windows_[j * length + i];
    }
  }                             // the padding (j ≥ count) stays zero from configure()
  if (!cached_keys_.empty()) {  // the visual search screens its candidates
    const auto stride = static_cast<std::size_t>(screen_stride_);
    for (std::size_t i = 0; i < length; ++i) {
      for (std::size_t j = 0; j < count; ++j) {
        screen_by_element_[i * stride + kCorrelationBlock + j] =
            static_cast<float>(replay_windows_[j * length + i]);
      }
    }  // the padding on either side stays zero from configure()
    // The shifted copies: the unaligned block of the rows at offset 16q + m is the aligned
    // block at 16q of copy m (an unaligned 64-byte load spans two cache lines, and nearly all
    // the screen's loads would be such).
    const auto size = static_cast<std::size_t>(screen_copy_size_);
#if defined(__x86_64__)
    if (simd_level_ == SimdLevel::kAvx512) {
      shiftedCopiesAvx512(screen_by_element_.data(), size, alignedScreenCopies());
    } else if (simd_level_ == SimdLevel::kAvx2) {
      shiftedCopiesAvx2(screen_by_element_.data(), size, alignedScreenCopies());
    } else {
      shiftedCopiesPortable(screen_by_element_.data(), size, alignedScreenCopies());
    }
#else
    shiftedCopiesPortable(screen_by_element_.data(), size, alignedScreenCopies());
#endif
  }
}

float* ShiftEstimator::alignedScreenCopies() {
  const auto address = reinterpret_cast<std::uintptr_t>(screen_copies_.data());
  const std::uintptr_t misalignment = address % 64;
  return screen_copies_.data() + (misalignment == 0 ? 0 : (64 - misalignment) / sizeof(float));
}

namespace {

// S[j − k] += Σ_i u_k,i · r_j,i over every teach window k and replay window j. Each c_j is
// summed in the order i = 0 … e−1 from 0, then added to S: exactly the operations of a scalar
// dot product (no contraction into FMA: the build passes -ffp-contract=off), so the result does
// not depend on the vector width. Two vectors of c_j at a time stay in registers across the e
// terms (a c array in memory would cost a load and a store per term). \a padded_count is a
// multiple of two vectors: the padding's zero windows add +0.0 to sums that are never −0.0
// (they start at +0.0), so they change nothing.
template <typename Vector>
[[gnu::always_inline]] inline void correlateWindows(const double* teach_windows, int teach_count,
                                                    const double* __restrict by_element,
                                                    int padded_count, int e,
                                                    double* __restrict shift_sums, int d) {
  constexpr int kLanes = sizeof(Vector) / sizeof(double);
  for (int k = 0; k < teach_count; ++k) {
    const double* u = teach_windows + static_cast<std::ptrdiff_t>(k) * e;
    double* row = shift_sums + (d - 1 - k);  // S[j − k] lives at j − k + d − 1
    for (int j0 = 0; j0 < padded_count; j0 += 2 * kLanes) {
      Vector low = {};
      Vector high = {};
      for (int i = 0; i < e; ++i) {
        const double ui = u[i];
        const double* r = by_element + static_cast<std::ptrdiff_t>(i) * padded_count + j0;
        Vector r_low;
        Vector r_high;
        __builtin_memcpy(&r_low, r, sizeof r_low);
        __builtin_memcpy(&r_high, r + kLanes, sizeof r_high);
        low += ui * r_low;
        high += ui * r_high;
      }
      Vector row_low;
      Vector row_high;
      __builtin_memcpy(&row_low, row + j0, sizeof row_low);
      __builtin_memcpy(&row_high, row + j0 + kLanes, sizeof row_high);
      row_low += low;
      row_high += high;
      __builtin_memcpy(row + j0, &row_low, sizeof row_low);
      __builtin_memcpy(row + j0 + kLanes, &row_high, sizeof row_high);
    }
  }
}

// GCC's generic vectors, loaded and stored unaligned (GCC does not keep a plain accumulator
// array in registers): 4 doubles are two SSE2 or NEON registers, one AVX2 register; 8 doubles
// one AVX-512 register.
using Double4 = double __attribute__((vector_size(32)));
using Double8 = double __attribute__((vector_size(64)));
static_assert(ShiftEstimator::kCorrelationBlock % (2 * 8) == 0);

void correlatePortable(const double* teach_windows, int teach_count, const double* by_element,
                       int padded_count, int e, double* shift_sums, int d) {
  correlateWindows<Double4>(teach_windows, teach_count, by_element, padded_count, e, shift_sums, d);
}

#if defined(__x86_64__)
[[gnu::target("avx2")]] void correlateAvx2(const double* teach_windows, int teach_count,
                                           const double* by_element, int padded_count, int e,
                                           double* shift_sums, int d) {
  correlateWindows<Double4>(teach_windows, teach_count, by_element, padded_count, e, shift_sums, d);
}
[[gnu::target("avx512f")]] void correlateAvx512(const double* teach_windows, int teach_count,
                                                const double* by_element, int padded_count, int e,
                                                double* shift_sums, int d) {
  correlateWindows<Double8>(teach_windows, teach_count, by_element, padded_count, e, shift_sums, d);
}
#endif

// The screen: S[s] = Σ_k Σ_i u_k,i · r_k+s,i in float, a vector of consecutive shifts s at a
// time, its sums in a register over every teach window k that reaches one of its shifts. A lane
// whose replay window k + s lies outside 0 … count−1 reads the rows' zero padding. Only the
// largest S is used, within the bound screenErrorBound() states, so the order of the sums is
// free; the loop over i is unrolled for the usual window lengths. The rows are read from the
// shifted copy in which the block is aligned (\a copies: kCorrelationBlock copies of
// \a copy_size values, copy m shifted left by m). \return the largest S, or 0 if larger (the
// shift vector's unreachable entries are 0: its maximum is never below it).
template <typename Vector, int kWindow>
[[gnu::always_inline]] inline float screenWindows(const float* teach_windows, int teach_count,
                                                  const float* __restrict copies, int copy_size,
                                                  int row_stride, int replay_count, int e_run,
                                                  int skip_iterations) {
  const int e = kWindow > 0 ? kWindow : e_run;
  constexpr int kLanes = sizeof(Vector) / sizeof(float);
  constexpr int kCopies = ShiftEstimator::kCorrelationBlock;
  static_assert(kLanes <= kCopies);
  Vector largest = {};
  for (int s0 = 1 - teach_count; s0 < replay_count; s0 += kLanes) {
    const int k_first = std::max(0, 1 - kLanes - s0);
    const int k_last = std::min(teach_count - 1, replay_count - 1 - s0);
    // Every lane sums at most k_last − k_first + 1 window pairs, each at most 1 (norms of 1):
    // a block of so few pairs that it cannot reach the caller's cutoff is not needed.
    if (k_last - k_first + 1 <= skip_iterations) {
      continue;
    }
    Vector sum = {};
    for (int k = k_first; k <= k_last; ++k) {
      const float* u = teach_windows + static_cast<std::ptrdiff_t>(k) * e;
      // Replay window k + s0 sits at offset kCopies + k + s0 of a row: aligned in copy m.
      const int offset = kCopies + k + s0;
      const int m = offset % kCopies;
      const float* r = copies + static_cast<std::ptrdiff_t>(m) * copy_size + (offset - m);
      Vector r_i;
      __builtin_memcpy(&r_i, r, sizeof r_i);
      Vector c = u[0] * r_i;
      for (int i = 1; i < e; ++i) {
        __builtin_memcpy(&r_i, r + static_cast<std::ptrdiff_t>(i) * row_stride, sizeof r_i);
        c += u[i] * r_i;
      }
      sum += c;
    }
    largest = sum > largest ? sum : largest;
  }
  float peak = 0.0F;
  for (int lane = 0; lane < kLanes; ++lane) {
    peak = std::max(peak, largest[lane]);
  }
  return peak;
}

struct ScreenArgs {
  const float* teach_windows;
  int teach_count;
  const float* copies;
  int copy_size;
  int row_stride;
  int replay_count;
  int e;
  int skip_iterations;  // lag blocks of at most this many window pairs are skipped
};

// screenWindows() with the loop over i unrolled for e = kWindow … 8, and not past that.
template <typename Vector, int kWindow = 3>
[[gnu::always_inline]] inline float screenAnyWindow(const ScreenArgs& a) {
  if constexpr (kWindow <= 8) {
    if (a.e == kWindow) {
      return screenWindows<Vector, kWindow>(a.teach_windows, a.teach_count, a.copies, a.copy_size,
                                            a.row_stride, a.replay_count, a.e, a.skip_iterations);
    }
    return screenAnyWindow<Vector, kWindow + 1>(a);
  } else {
    return screenWindows<Vector, 0>(a.teach_windows, a.teach_count, a.copies, a.copy_size,
                                    a.row_stride, a.replay_count, a.e, a.skip_iterations);
  }
}

// kCorrelationBlock copies of \a size values (a multiple of kCorrelationBlock) of \a from,
// copy m from from[m] on, into \a to (64-byte aligned). \a from holds size + 2 ·
// kCorrelationBlock values.
template <typename Vector>
[[gnu::always_inline]] inline void shiftedCopies(const float* __restrict from, std::size_t size,
                                                 float* __restrict to) {
  constexpr std::size_t kLanes = sizeof(Vector) / sizeof(float);
  for (std::size_t m = 0; m < ShiftEstimator::kCorrelationBlock; ++m) {
    for (std::size_t x = 0; x < size; x += kLanes) {
      Vector v;
      __builtin_memcpy(&v, from + m + x, sizeof v);
      __builtin_memcpy(to + m * size + x, &v, sizeof v);
    }
  }
}

using Float8 = float __attribute__((vector_size(32)));
using Float16 = float __attribute__((vector_size(64)));

float screenPortable(const ScreenArgs& a) {
  return screenAnyWindow<Float8>(a);
}
void shiftedCopiesPortable(const float* from, std::size_t size, float* to) {
  shiftedCopies<Float8>(from, size, to);
}

#if defined(__x86_64__)
[[gnu::target("avx2")]] float screenAvx2(const ScreenArgs& a) {
  return screenAnyWindow<Float8>(a);
}
[[gnu::target("avx2")]] void shiftedCopiesAvx2(const float* from, std::size_t size, float* to) {
  shiftedCopies<Float8>(from, size, to);
}
[[gnu::target("avx512f")]] float screenAvx512(const ScreenArgs& a) {
  return screenAnyWindow<Float16>(a);
}
[[gnu::target("avx512f")]] void shiftedCopiesAvx512(const float* from, std::size_t size,
                                                    float* to) {
  shiftedCopies<Float16>(from, size, to);
}
#endif

}  // namespace

bool ShiftEstimator::setSimdLevel(SimdLevel level) {
  if (!simdLevelSupported(level)) {
    return false;
  }
  simd_level_ = level;
  return true;
}

void ShiftEstimator::estimateAgainstReplay(std::span<const ChangeValue> teach,
                                           std::span<double> shift_vector) {
  normalizeWindows(teach, bins_ - window_, teach_windows_.data());  // k = 0 … d−e−1
  correlate(teach_windows_.data(), shift_vector);
}

void ShiftEstimator::correlate(const double* teach_windows, std::span<double> shift_vector) {
  const int d = bins_;
  const int e = window_;
  const int teach_count = d - e;  // k = 0 … d−e−1
  std::fill(shift_sums_.begin(), shift_sums_.end(), 0.0);
  const double* by_element = replay_by_element_.data();
  double* sums = shift_sums_.data();
#if defined(__x86_64__)
  if (simd_level_ == SimdLevel::kAvx512) {
    correlateAvx512(teach_windows, teach_count, by_element, padded_count_, e, sums, d);
  } else if (simd_level_ == SimdLevel::kAvx2) {
    correlateAvx2(teach_windows, teach_count, by_element, padded_count_, e, sums, d);
  } else {
    correlatePortable(teach_windows, teach_count, by_element, padded_count_, e, sums, d);
  }
#else
  correlatePortable(teach_windows, teach_count, by_element, padded_count_, e, sums, d);
#endif
  // 2d − 1 values (the padding's entries past them are zero).
  std::copy_n(shift_sums_.begin(), std::min(shift_vector.size(), shift_sums_.size()),
              shift_vector.begin());
}

void ShiftEstimator::configureTeachCache(std::size_t slots) {
  cached_windows_.assign(slots * teach_windows_.size(), 0.0);
  cached_screen_windows_.assign(slots * teach_windows_.size(), 0.0F);
  cached_keys_.assign(slots, kNoKey);
}

bool ShiftEstimator::teachCached(std::size_t key) const {
  return !cached_keys_.empty() && cached_keys_[key % cached_keys_.size()] == key;
}

void ShiftEstimator::cacheTeach(std::size_t key, std::span<const ChangeValue> teach) {
  const std::size_t slot = key % cached_keys_.size();
  const std::size_t size = teach_windows_.size();
  double* windows = cached_windows_.data() + slot * size;
  normalizeWindows(teach, bins_ - window_, windows);
  float* screen = cached_screen_windows_.data() + slot * size;
  for (std::size_t i = 0; i < size; ++i) {
    screen[i] = static_cast<float>(windows[i]);
  }
  cached_keys_[slot] = key;
}

double ShiftEstimator::screenAgainstCachedTeach(std::size_t key, double cutoff) {
  const std::size_t slot = key % cached_keys_.size();
  const float* windows = cached_screen_windows_.data() + slot * teach_windows_.size();
  const int d = bins_;
  const int e = window_;
  // A block of lags whose every lane sums at most n window pairs screens at most
  // n · (1 + 1e-6) + screenErrorBound(): the exact entries are sums of n products of windows
  // whose norms are 1 within a few double roundings, and the screen is within the bound of
  // them. The blocks with every n so small that this stays below the cutoff are skipped.
  int skip_iterations = -1;
  if (cutoff > screen_error_bound_) {  // also false for a NaN or −∞ cutoff: nothing skipped
    const double pairs = (cutoff - screen_error_bound_) / (1.0 + 1e-6);
    skip_iterations = static_cast<int>(std::min(std::ceil(pairs) - 1.0, static_cast<double>(d)));
  }
  const ScreenArgs args{windows,   d - e, alignedScreenCopies(), screen_copy_size_, screen_stride_,
                        d - e + 1, e,     skip_iterations};
  float peak = 0.0F;
#if defined(__x86_64__)
  if (simd_level_ == SimdLevel::kAvx512) {
    peak = screenAvx512(args);
  } else if (simd_level_ == SimdLevel::kAvx2) {
    peak = screenAvx2(args);
  } else {
    peak = screenPortable(args);
  }
#else
  peak = screenPortable(args);
#endif
  return static_cast<double>(peak);
}

void ShiftEstimator::estimateAgainstCachedTeach(std::size_t key, std::span<double> shift_vector) {
  const std::size_t slot = key % cached_keys_.size();
  correlate(cached_windows_.data() + slot * teach_windows_.size(), shift_vector);
}

void ShiftEstimator::clearTeachCache() {
  std::fill(cached_keys_.begin(), cached_keys_.end(), kNoKey);
}

int ShiftEstimator::pairCount(int shift_columns) const {
  // Pairs (k, j) with j − k = s, 0 <= k <= d−e−1, 0 <= j <= d−e.
  const int k_min = std::max(0, -shift_columns);
  const int k_max = std::min(bins_ - window_ - 1, bins_ - window_ - shift_columns);
  return std::max(0, k_max - k_min + 1);
}

}  // namespace divsnav::core
