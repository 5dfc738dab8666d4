#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "divsnav/msg/messages.h"

namespace divsnav::nav {

/// \brief How OdometryHistory::at() answered.
enum class OdometryLookupStatus : std::uint8_t {
  kInterpolated,  ///< between two samples (or on one): interpolated linearly
  kHeld,          ///< after the newest sample by at most max_hold_ns: the newest, held
  kStale,         ///< after the newest sample by more than max_hold_ns: odometry is stale
  kTooOld,        ///< before the oldest sample kept: the history does not reach back that far
  kEmpty,         ///< no sample yet
};

/// \brief Odometry at one instant, as OdometryHistory::at() found it.
struct OdometryLookup {
  OdometryLookupStatus status = OdometryLookupStatus::kEmpty;
  /// The odometry at the asked time (timestamp_ns = that time). kInterpolated, kHeld: the
  /// answer. kStale: the newest sample's values; kTooOld: the oldest's (never use them as
  /// the odometry of the asked time); kEmpty: zeros.
  msg::Odometry odometry;

  /// \brief The answer may be used: kInterpolated or kHeld. Otherwise the caller has a
  /// stale-input condition (the daemon faults with odometry_stale).
  [[nodiscard]] bool valid() const {
    return status == OdometryLookupStatus::kInterpolated || status == OdometryLookupStatus::kHeld;
  }
};

/// \brief The recent odometry samples, to find the odometry at a camera frame's capture time.
///
/// A ring of msg::Odometry samples, oldest overwritten, with a fixed capacity allocated by
/// configure(). at(t) interpolates linearly between the two samples around t: x, y and the
/// distance linearly, the heading along the shorter way between the two (wrapped to
/// (−π, π]). After the newest sample it holds the newest for up to max_hold_ns (a frame is
/// often captured a little after the last encoder report arrived; at 0.3 m/s a 20 ms hold is
/// 6 mm) and reports kStale beyond; before the oldest it reports kTooOld. Neither is
/// extrapolated.
///
/// State: unconfigured (capacity 0: push() refuses) →configure()→ ready. Real-time safe:
/// push(), at(), clear() do no allocation, lock or I/O (at() is a binary search). Not
/// thread-safe: one thread pushes and looks up.
class OdometryHistory {
 public:
  /// \brief Reserves \a capacity samples (≥ 2) and sets the hold bound \a max_hold_ns (≥ 0).
  /// Allocates; not real-time safe. Forgets every sample.
  /// \return an error sentence when an argument is out of range.
  [[nodiscard]] std::optional<std::string> configure(std::size_t capacity,
                                                     std::int64_t max_hold_ns);

  /// \brief Appends \a sample. Samples must come in non-decreasing timestamp order.
  /// \return false (and counts it in refused()) when \a sample is older than the newest or
  ///         the history is not configured.
  bool push(const msg::Odometry& sample);

  /// \brief The odometry at \a timestamp_ns (CLOCK_MONOTONIC, the samples' time base).
  [[nodiscard]] OdometryLookup at(std::int64_t timestamp_ns) const;

  /// \brief Forgets every sample (a new odometry origin); keeps the capacity.
  void clear();

  [[nodiscard]] std::size_t size() const { return size_; }
  [[nodiscard]] std::size_t capacity() const { return samples_.size(); }
  [[nodiscard]] bool empty() const { return size_ == 0; }
  /// \brief The newest sample. Only when !empty().
  [[nodiscard]] const msg::Odometry& newest() const { return sample(size_ - 1); }
  /// \brief The oldest sample kept. Only when !empty().
  [[nodiscard]] const msg::Odometry& oldest() const { return sample(0); }
  /// \brief Samples push() refused (out of order or unconfigured).
  [[nodiscard]] std::uint64_t refused() const { return refused_; }

 private:
  /// The \a i-th sample kept, 0 = oldest.
  [[nodiscard]] const msg::Odometry& sample(std::size_t i) const {
    return samples_[(head_ + i) % samples_.size()];
  }

  std::vector<msg::Odometry> samples_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::int64_t max_hold_ns_ = 0;
  std::uint64_t refused_ = 0;
};

}  // namespace divsnav::nav
