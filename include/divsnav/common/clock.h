#pragma once

// The daemon's one time base: CLOCK_MONOTONIC in nanoseconds, read in one place. Message
// timestamps (timestamp_ns), V4L2 buffer times and CAN receive times all use it.

#include <cstdint>

namespace divsnav::common {

/// \brief Now on CLOCK_MONOTONIC, nanoseconds since an arbitrary fixed point (boot). Never
/// goes backwards, does not jump with the wall clock. Real-time safe: one vDSO call, no
/// allocation, no lock; any thread.
[[nodiscard]] std::int64_t monotonicNowNs() noexcept;

/// \brief Now on CLOCK_REALTIME (the wall clock), nanoseconds since the Unix epoch. It can jump
/// (NTP, the operator); use it only to label or convert times, never to measure intervals.
/// Real-time safe; any thread.
[[nodiscard]] std::int64_t realtimeNowNs() noexcept;

}  // namespace divsnav::common
