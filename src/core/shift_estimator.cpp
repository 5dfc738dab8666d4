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
  replay_by_element_.assign(replay_windows_.size(), 0.0);
  correlations_.assign(static_cast<std::size_t>(bins) - static_cast<std::size_t>(window) + 1, 0.0);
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
  const auto length = static_cast<std::size_t>(e);
  for (std::size_t j = 0; j < count; ++j) {
    for (std::size_t i = 0; i < length; ++i) {
      replay_by_element_[i * count + j] = replay_windows_[j * length + i];
    }
  }
}

namespace {

// S[j − k] += Σ_i u_k,i · r_j,i over every teach window k and replay window j. Each c_j is
// summed in the order i = 0 … e−1 from 0, then added to S: exactly the operations of a scalar
// dot product (no contraction into FMA: -std=c++20 means -ffp-contract=off), so the result does
// not depend on the vector width. Eight c_j at a time stay in registers across the e terms (a
// c array in memory would cost a load and a store per term).
[[gnu::always_inline]] inline void correlateWindows(const double* teach_windows, int teach_count,
                                                    const double* __restrict by_element,
                                                    int replay_count, int e, double* /*c*/,
                                                    double* __restrict shift_vector, int d) {
  // GCC's generic vectors (4 doubles: two SSE2 or NEON registers, one AVX2 register), loaded
  // and stored unaligned: GCC does not keep a plain 8-value accumulator array in registers.
  using Double4 = double __attribute__((vector_size(32)));
  constexpr int kBlock = 8;
  for (int k = 0; k < teach_count; ++k) {
    const double* u = teach_windows + static_cast<std::ptrdiff_t>(k) * e;
    double* row = shift_vector + (d - 1 - k);  // S[j − k] lives at j − k + d − 1
    int j0 = 0;
    for (; j0 + kBlock <= replay_count; j0 += kBlock) {
      Double4 low = {0.0, 0.0, 0.0, 0.0};
      Double4 high = low;
      for (int i = 0; i < e; ++i) {
        const double ui = u[i];
        const double* r = by_element + static_cast<std::ptrdiff_t>(i) * replay_count + j0;
        Double4 r_low;
        Double4 r_high;
        __builtin_memcpy(&r_low, r, sizeof r_low);
        __builtin_memcpy(&r_high, r + 4, sizeof r_high);
        low += ui * r_low;
        high += ui * r_high;
      }
      Double4 row_low;
      Double4 row_high;
      __builtin_memcpy(&row_low, row + j0, sizeof row_low);
      __builtin_memcpy(&row_high, row + j0 + 4, sizeof row_high);
      row_low += low;
      row_high += high;
      __builtin_memcpy(row + j0, &row_low, sizeof row_low);
      __builtin_memcpy(row + j0 + 4, &row_high, sizeof row_high);
    }
    for (int j = j0; j < replay_count; ++j) {
      double acc = 0.0;
      for (int i = 0; i < e; ++i) {
        acc += u[i] * by_element[static_cast<std::ptrdiff_t>(i) * replay_count + j];
      }
      row[j] += acc;
    }
  }
}

void correlatePortable(const double* teach_windows, int teach_count, const double* by_element,
                       int replay_count, int e, double* c, double* shift_vector, int d) {
  correlateWindows(teach_windows, teach_count, by_element, replay_count, e, c, shift_vector, d);
}

#if defined(__x86_64__)
[[gnu::target("avx2")]] void correlateAvx2(const double* teach_windows, int teach_count,
                                           const double* by_element, int replay_count, int e,
                                           double* c, double* shift_vector, int d) {
  correlateWindows(teach_windows, teach_count, by_element, replay_count, e, c, shift_vector, d);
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
  const int teach_count = d - e;       // k = 0 … d−e−1
  const int replay_count = d - e + 1;  // j = 0 … d−e
  std::fill(shift_vector.begin(), shift_vector.end(), 0.0);
#if defined(__x86_64__)
  if (simd_level_ != SimdLevel::kPortable) {
    correlateAvx2(teach_windows, teach_count, replay_by_element_.data(), replay_count, e,
                  correlations_.data(), shift_vector.data(), d);
    return;
  }
#endif
  correlatePortable(teach_windows, teach_count, replay_by_element_.data(), replay_count, e,
                    correlations_.data(), shift_vector.data(), d);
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
