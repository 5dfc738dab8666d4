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

// S[j − k] += Σ_i u_k,i · r_j,i over every teach window k and replay window j. c_j is computed
// for every j at once, each sum in the order i = 0 … e−1: the vectorised loop runs over j, so
// every c_j sees exactly the operations of a scalar dot product (no contraction into FMA:
// -std=c++20 means -ffp-contract=off) and the result does not depend on the vector width.
[[gnu::always_inline]] inline void correlateWindows(const double* teach_windows, int teach_count,
                                                    const double* __restrict by_element,
                                                    int replay_count, int e, double* __restrict c,
                                                    double* __restrict shift_vector, int d) {
  for (int k = 0; k < teach_count; ++k) {
    const double* u = teach_windows + static_cast<std::ptrdiff_t>(k) * e;
    std::fill(c, c + replay_count, 0.0);
    for (int i = 0; i < e; ++i) {
      const double ui = u[i];
      const double* r = by_element + static_cast<std::ptrdiff_t>(i) * replay_count;
      for (int j = 0; j < replay_count; ++j) {
        c[j] += ui * r[j];
      }
    }
    double* row = shift_vector + (d - 1 - k);  // S[j − k] lives at j − k + d − 1
    for (int j = 0; j < replay_count; ++j) {
      row[j] += c[j];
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
  const int d = bins_;
  const int e = window_;
  const int teach_count = d - e;       // k = 0 … d−e−1
  const int replay_count = d - e + 1;  // j = 0 … d−e
  normalizeWindows(teach, teach_count, teach_windows_.data());
  std::fill(shift_vector.begin(), shift_vector.end(), 0.0);
#if defined(__x86_64__)
  if (simd_level_ != SimdLevel::kPortable) {
    correlateAvx2(teach_windows_.data(), teach_count, replay_by_element_.data(), replay_count, e,
                  correlations_.data(), shift_vector.data(), d);
    return;
  }
#endif
  correlatePortable(teach_windows_.data(), teach_count, replay_by_element_.data(), replay_count, e,
                    correlations_.data(), shift_vector.data(), d);
}

int ShiftEstimator::pairCount(int shift_columns) const {
  // Pairs (k, j) with j − k = s, 0 <= k <= d−e−1, 0 <= j <= d−e.
  const int k_min = std::max(0, -shift_columns);
  const int k_max = std::min(bins_ - window_ - 1, bins_ - window_ - shift_columns);
  return std::max(0, k_max - k_min + 1);
}

}  // namespace divsnav::core
