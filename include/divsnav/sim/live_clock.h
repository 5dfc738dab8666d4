#pragma once

#include <atomic>
#include <cstdint>

#include "divsnav/hardware/clock.h"

namespace divsnav::sim {

class LiveRobot;

/// \brief The clock of the live simulated robot (`divsd --sim`): hw::Clock on simulated time
/// that runs K times faster than CLOCK_MONOTONIC, for threads that really sleep.
///
/// nowNs() = kStartNs + (CLOCK_MONOTONIC − wall0) · K, where wall0 is the CLOCK_MONOTONIC time
/// of construction: the clock runs from construction, starting at kStartNs (1 s, so that no
/// real timestamp is 0, which several receivers read as "never"). sleepUntil() is
/// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) at the wall time of the deadline
/// (wallDeadlineNs()), resumed after signals, and loops until nowNs() has reached the
/// deadline, so it never returns early.
///
/// The world's bound. While a LiveRobot's world thread runs, the clock never runs ahead of the
/// simulated world by more than a small lead (LiveRobot says how much: at least 20 ms):
/// nowNs() ≤ world time + lead. When the world cannot keep up with K (rendering too slow for
/// the frame rate times K, an overloaded machine), the clock holds at that bound and the world
/// shifts wall0 forward (the mapping slews), so simulated time then runs slower than K × wall
/// time instead of running away from the physics; it never jumps and never goes backwards.
/// Every camera and CAN timestamp the world hands out is ≤ nowNs() by the time a reader sees
/// it. A sleeper whose wall deadline passed while the clock was held back waits on, polling
/// every 100 µs of wall time until the world has caught up. holdBackNs() sums how much
/// simulated time the clock lost that way. Before the world starts and after it stops, the
/// clock runs freely at K × wall time.
///
/// Thread safety: nowNs(), sleepUntil() and wallDeadlineNs() from any number of threads.
/// Real-time safe: no allocation, lock or log; sleepUntil() makes the syscall it promises.
class LiveClock final : public hw::Clock {
 public:
  /// \brief nowNs() at construction, nanoseconds.
  static constexpr std::int64_t kStartNs = 1'000'000'000;

  /// \brief Starts the clock now at \a speed × wall time (\a speed > 0; the caller validates).
  explicit LiveClock(double speed);
  LiveClock(const LiveClock&) = delete;
  LiveClock& operator=(const LiveClock&) = delete;

  /// \brief Simulated now, nanoseconds. Never goes backwards, across all threads.
  [[nodiscard]] std::int64_t nowNs() const override;
  /// \brief Returns once nowNs() ≥ \a deadline_ns (at once when it already is).
  void sleepUntil(std::int64_t deadline_ns) override;
  /// \brief The CLOCK_MONOTONIC time, ns, at which nowNs() reaches \a sim_ns under the current
  /// mapping, for a caller's own wakeable waits (eventfd, futex, condition variable with
  /// CLOCK_MONOTONIC). The mapping only ever moves later: after such a wait, check nowNs()
  /// and wait again from a fresh wallDeadlineNs() when it has not reached the deadline yet
  /// (it is in the past while the world holds the clock back: hw::Clock::wakeDeadlineNs() then
  /// waits kHeldClockPollNs).
  [[nodiscard]] std::int64_t wallDeadlineNs(std::int64_t sim_ns) const;
  /// \brief hw::Clock's name for wallDeadlineNs() (what a futex or poll() wait needs).
  [[nodiscard]] std::int64_t monotonicDeadlineNs(std::int64_t deadline_ns) const override {
    return wallDeadlineNs(deadline_ns);
  }
  /// \brief K, simulated seconds per wall second.
  [[nodiscard]] double speed() const { return speed_; }
  /// \brief Simulated time the clock lost to a world that could not keep up, ns.
  [[nodiscard]] std::int64_t holdBackNs() const {
    return held_back_ns_.load(std::memory_order_relaxed);
  }

 private:
  friend class LiveRobot;

  /// K × wall time without the world's bound, for \a wall_ns (CLOCK_MONOTONIC).
  [[nodiscard]] std::int64_t scaledNs(std::int64_t wall_ns) const;
  // World thread only.
  /// From now on nowNs() ≤ \a world_ns + \a lead_ns (the world has reached \a world_ns).
  void bindWorld(std::int64_t world_ns, std::int64_t lead_ns);
  /// The world has reached \a world_ns (release: its frames up to then are published).
  void publishWorld(std::int64_t world_ns) { world_ns_.store(world_ns, std::memory_order_release); }
  /// Moves wall0 forward so that K × wall time is \a sim_ns now (when it is later than that).
  void holdBack(std::int64_t sim_ns);
  /// The world stopped: free-running again, from where the clock is (no jump).
  void unbindWorld();

  static constexpr std::int64_t kUnbound = INT64_MAX / 4;

  const double speed_;
  std::atomic<std::int64_t> wall0_ns_;
  std::atomic<std::int64_t> world_ns_{kUnbound};
  std::atomic<std::int64_t> lead_ns_{0};
  std::atomic<std::int64_t> held_back_ns_{0};
  mutable std::atomic<std::int64_t> last_ns_{kStartNs};
};

}  // namespace divsnav::sim
