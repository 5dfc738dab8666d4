#pragma once

#include <cstdint>

#include "divsnav/common/clock.h"

namespace divsnav::hw {

/// \brief The time base a loop runs on: CLOCK_MONOTONIC on the robot (MonotonicClock),
/// simulated time in the lockstep simulator (sim::SimClock). Nanoseconds; the same time base
/// as every message's timestamp_ns.
class Clock {
 public:
  Clock() = default;
  virtual ~Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  Clock(Clock&&) = delete;
  Clock& operator=(Clock&&) = delete;
  /// \brief Now, nanoseconds. Never goes backwards. Real-time safe.
  [[nodiscard]] virtual std::int64_t nowNs() const = 0;
  /// \brief Returns once nowNs() ≥ \a deadline_ns (at once when it already is). Each
  /// implementation says how it waits; none returns before the deadline.
  virtual void sleepUntil(std::int64_t deadline_ns) = 0;
  /// \brief The CLOCK_MONOTONIC time, ns, at which this clock reaches \a deadline_ns: the same
  /// value on CLOCK_MONOTONIC itself (the default), the wall time of a simulated deadline on a
  /// clock that runs faster than wall time. For threads that wait on something else than this
  /// clock (a futex, poll()) with one of its deadlines.
  [[nodiscard]] virtual std::int64_t monotonicDeadlineNs(std::int64_t deadline_ns) const {
    return deadline_ns;
  }

  /// \brief How often a waiter looks again while a simulated clock is held back, ns.
  static constexpr std::int64_t kHeldClockPollNs = 100'000;
  /// \brief The CLOCK_MONOTONIC time to wake at, for a wait until \a deadline_ns on something
  /// else than this clock: monotonicDeadlineNs(), or kHeldClockPollNs from now when that has
  /// passed while nowNs() has not reached the deadline — a simulated clock held back by a world
  /// that cannot keep up, where waiting until a past time would return at once and spin (at a
  /// real-time priority, on the CPU the world needs to catch up). After the wait, look at
  /// nowNs() and wait again if it is still before the deadline. On CLOCK_MONOTONIC itself it is
  /// always monotonicDeadlineNs(). Real-time safe.
  [[nodiscard]] std::int64_t wakeDeadlineNs(std::int64_t deadline_ns) const {
    const std::int64_t wake_ns = monotonicDeadlineNs(deadline_ns);
    const std::int64_t mono_ns = common::monotonicNowNs();
    if (wake_ns > mono_ns || nowNs() >= deadline_ns) {
      return wake_ns;
    }
    return mono_ns + kHeldClockPollNs;
  }
};

/// \brief Clock on CLOCK_MONOTONIC: nowNs() is common::monotonicNowNs(), sleepUntil() is
/// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) resumed after signals (EINTR), so a
/// fixed-rate loop's period does not drift. Real-time safe (a syscall, no allocation, lock or
/// log); thread-safe (no state).
class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t nowNs() const override;
  void sleepUntil(std::int64_t deadline_ns) override;
};

}  // namespace divsnav::hw
