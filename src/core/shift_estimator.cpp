#include "divsnav/core/shift_estimator.h"

#include <algorithm>
#include <cmath>

namespace divsnav::core {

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
  return std::nullopt;
}

void ShiftEstimator::normalizeWindows(std::span<const ChangeValue> vector, int count,
                                      double* out) const {
  const int e = window_;
  for (int k = 0; k < count; ++k) {
    const ChangeValue* x = vector.data() + k;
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
  }  // the padding (j ≥ count) stays zero from configure()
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
  cached_keys_.assign(slots, kNoKey);
}

bool ShiftEstimator::teachCached(std::size_t key) const {
  return !cached_keys_.empty() && cached_keys_[key % cached_keys_.size()] == key;
}

void ShiftEstimator::cacheTeach(std::size_t key, std::span<const ChangeValue> teach) {
  const std::size_t slot = key % cached_keys_.size();
  normalizeWindows(teach, bins_ - window_, cached_windows_.data() + slot * teach_windows_.size());
  cached_keys_[slot] = key;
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
