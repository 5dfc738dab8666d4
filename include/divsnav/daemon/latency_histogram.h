#pragma once

#include <array>
#include <cstdint>

namespace divsnav::daemon {

/// \brief Durations (loop period jitter, capture-to-command latency) counted into fixed
/// buckets, for percentiles without keeping the samples: 1 µs buckets up to kFineLimit_us, then
/// 1 ms buckets up to kCoarseLimit_us, then one overflow bucket. The maximum is kept exactly.
///
/// add() is O(1), allocation- and lock-free (real-time safe); percentile() scans the buckets
/// (a few thousand counters): call it once in a while, not per sample. Not thread-safe.
class LatencyHistogram {
 public:
  static constexpr std::int64_t kFineLimit_us = 4096;
  static constexpr std::int64_t kCoarseLimit_us = 1'000'000;

  /// \brief Counts one duration, ns (negative counts as 0).
  void add(std::int64_t duration_ns);
  /// \brief The \a p-th percentile (0 < p ≤ 100), µs: the upper edge of the bucket that
  /// holds it, never above the maximum; 0 when empty.
  [[nodiscard]] double percentile_us(double p) const;
  [[nodiscard]] double max_us() const { return static_cast<double>(max_ns_) * 1e-3; }
  [[nodiscard]] std::uint64_t count() const { return count_; }
  void clear();

 private:
  static constexpr std::size_t kFineBuckets = kFineLimit_us;
  static constexpr std::size_t kCoarseBuckets = (kCoarseLimit_us - kFineLimit_us) / 1000 + 1;
  std::array<std::uint32_t, kFineBuckets + kCoarseBuckets + 1> buckets_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

}  // namespace divsnav::daemon
