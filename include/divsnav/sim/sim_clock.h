#pragma once

#include <algorithm>
#include <cstdint>

#include "divsnav/hardware/clock.h"

namespace divsnav::sim {

/// \brief Simulated time for lockstep simulation: hw::Clock whose time moves only when told.
///
/// The simulation advances it (advanceTo(), advanceBy(): the physics has run that far).
/// sleepUntil() never blocks: it advances the clock to the deadline when that is later than
/// now (the sleeper's time has passed, as it would on the robot) and records the deadline
/// (lastDeadlineNs()), then returns at once. Time never goes backwards. Real-time safe; not
/// thread-safe (the lockstep loop is one thread).
class SimClock final : public hw::Clock {
 public:
  explicit SimClock(std::int64_t start_ns = 0) : now_ns_(start_ns) {}

  [[nodiscard]] std::int64_t nowNs() const override { return now_ns_; }
  /// \brief Advances to \a deadline_ns (when later) and returns at once.
  void sleepUntil(std::int64_t deadline_ns) override {
    last_deadline_ns_ = deadline_ns;
    ++sleeps_;
    advanceTo(deadline_ns);
  }

  /// \brief Sets the time to \a now_ns; an earlier time is ignored (never backwards).
  void advanceTo(std::int64_t now_ns) { now_ns_ = std::max(now_ns_, now_ns); }
  /// \brief Moves the time on by \a dt_ns (≥ 0; a negative step is ignored).
  void advanceBy(std::int64_t dt_ns) { now_ns_ += std::max<std::int64_t>(dt_ns, 0); }
  /// \brief The deadline of the last sleepUntil() (0: none yet).
  [[nodiscard]] std::int64_t lastDeadlineNs() const { return last_deadline_ns_; }
  /// \brief sleepUntil() calls so far.
  [[nodiscard]] std::uint64_t sleeps() const { return sleeps_; }

 private:
  std::int64_t now_ns_;
  std::int64_t last_deadline_ns_ = 0;
  std::uint64_t sleeps_ = 0;
};

}  // namespace divsnav::sim
