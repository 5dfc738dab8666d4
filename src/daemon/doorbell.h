#pragma once

#include <atomic>
#include <cstdint>

namespace divsnav::daemon {

/// \brief A wake-up between the daemon's threads: the producer rings it after handing data over
/// (an SPSC ring, a latest-value slot), the consumer sleeps on it with a deadline.
///
/// Built on the Linux futex: ring() is one atomic increment, and a FUTEX_WAKE only while a
/// waiter is inside a wait (a wake-up of a sleeping thread costs the ringer several µs in a
/// virtual machine; a ring while the consumer is busy or polling costs it none). The waits are
/// FUTEX_WAIT (relative timeout) or FUTEX_WAIT_BITSET on CLOCK_MONOTONIC (absolute deadline:
/// the semantics of clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), so a fixed-rate loop does
/// not drift, but one that a ring() can end early). There is no lost wake-up: a waiter passes
/// the count it saw before it last looked at the data (seen()), and a ring() after that makes
/// the wait return at once; a waiter counts itself in before the kernel compares the count,
/// and a ringer reads that after its increment (both sequentially consistent), so either the
/// ringer sees the waiter and wakes it or the kernel sees the new count and does not sleep.
/// No allocation, no lock, no log: real-time safe on both sides.
///
/// Thread safety: any number of ringers; one waiter at a time.
class Doorbell {
 public:
  /// \brief The count to pass to the next wait: read it BEFORE checking for data.
  [[nodiscard]] std::uint32_t seen() const { return count_.load(std::memory_order_acquire); }
  /// \brief Wakes the waiter (or makes its next wait with an older count return at once).
  void ring();
  /// \brief Sleeps until a ring() after \a seen or until \a timeout_ns has passed.
  /// \return true when rung.
  bool waitFor(std::uint32_t seen, std::int64_t timeout_ns);
  /// \brief Sleeps until a ring() after \a seen or until CLOCK_MONOTONIC reaches \a deadline_ns.
  /// \return true when rung (before the deadline).
  bool waitUntil(std::uint32_t seen, std::int64_t deadline_ns);

  /// \brief How many rings made a FUTEX_WAKE (a waiter was inside a wait), for tests.
  [[nodiscard]] std::uint64_t wakeCalls() const {
    return wake_calls_.load(std::memory_order_relaxed);
  }

 private:
  // waitUntil()'s futex loop, with this waiter counted in waiters_.
  bool sleepUntil(std::uint32_t seen, std::int64_t deadline_ns);

  std::atomic<std::uint32_t> count_{0};
  std::atomic<std::uint32_t> waiters_{0};  // threads inside waitUntil()
  std::atomic<std::uint64_t> wake_calls_{0};
};

}  // namespace divsnav::daemon
