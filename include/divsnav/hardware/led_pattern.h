#pragma once

#include <cstdint>

#include "divsnav/msg/messages.h"

namespace divsnav::hw {

/// \brief What the status LED shows.
enum class LedMode : std::uint8_t {
  kOff,         ///< dark
  kOn,          ///< lit
  kSlowBlink,   ///< 50 % duty at the slow rate
  kFastBlink,   ///< 50 % duty at the fast rate
  kShortFlash,  ///< a short flash (1/8 of the slow period) once per slow period
};

/// \brief The daemon's mode as the status LED shows it (issue 10): idle off, teaching slow
/// blink, replaying on, fault fast blink; paused a short flash once per slow period (mostly
/// dark, distinct from every other mode: "waiting for a press"). An out-of-range value shows
/// as a fault. Real-time safe.
[[nodiscard]] constexpr LedMode ledModeFor(msg::Mode mode) {
  switch (mode) {
    case msg::Mode::kIdle:
      return LedMode::kOff;
    case msg::Mode::kTeaching:
      return LedMode::kSlowBlink;
    case msg::Mode::kReplaying:
      return LedMode::kOn;
    case msg::Mode::kPaused:
      return LedMode::kShortFlash;
    case msg::Mode::kFault:
      return LedMode::kFastBlink;
  }
  return LedMode::kFastBlink;
}

/// \brief The status LED's level over time for a mode (pure logic: no I/O, no clock of its
/// own, no allocation; real-time safe; one thread, or const calls from several).
///
/// Times are CLOCK_MONOTONIC nanoseconds (any non-negative time base works). A blink mode's
/// phase starts at the set() that entered it: the LED is lit from that instant for the on
/// time, then dark for the rest of the period, and so on. The level at any time is computed
/// from that start with integer arithmetic (period and on time are whole nanoseconds), so it
/// never drifts however long the mode lasts. A driving thread calls set() when the mode
/// changes, writes level(now) and sleeps until nextChangeNs(now).
///
/// State: the current mode and the time its phase started (kOff from time 0 at construction).
class LedPattern {
 public:
  /// Rates outside [kMinRateHz, kMaxRateHz] are clamped to it; NaN takes the default.
  static constexpr double kMinRateHz = 0.01;
  static constexpr double kMaxRateHz = 1000.0;
  /// kShortFlash is lit for slow period / kFlashDivisor.
  static constexpr std::int64_t kFlashDivisor = 8;

  /// \brief Blink rates: \a slow_hz for kSlowBlink and kShortFlash, \a fast_hz for kFastBlink
  /// (periods 1e9 / rate, rounded to whole ns). Starts in kOff.
  explicit LedPattern(double slow_hz = 1.0, double fast_hz = 5.0);

  /// \brief Shows \a mode from \a now_ns. A change of mode restarts the blink phase (a blink
  /// mode lights the LED at once); setting the mode already shown changes nothing, so it may
  /// be called every cycle.
  void set(LedMode mode, std::int64_t now_ns);
  /// \brief The LED is lit at \a now_ns (true) or dark. \a now_ns before the phase start is
  /// extrapolated backwards along the same pattern.
  [[nodiscard]] bool level(std::int64_t now_ns) const;
  /// \brief The first time after \a now_ns at which level() changes, ns; INT64_MAX for the
  /// steady modes (kOff, kOn), and saturated at INT64_MAX.
  [[nodiscard]] std::int64_t nextChangeNs(std::int64_t now_ns) const;

  [[nodiscard]] LedMode mode() const { return mode_; }
  /// \brief When the current mode's phase started (the set() that entered it), ns.
  [[nodiscard]] std::int64_t phaseStartNs() const { return start_ns_; }
  /// \brief Period of kSlowBlink and kShortFlash, ns.
  [[nodiscard]] std::int64_t slowPeriodNs() const { return slow_period_ns_; }
  /// \brief Period of kFastBlink, ns.
  [[nodiscard]] std::int64_t fastPeriodNs() const { return fast_period_ns_; }

 private:
  /// Period and lit time of the current mode (period 0: a steady mode).
  struct Phase {
    std::int64_t period_ns = 0;
    std::int64_t on_ns = 0;
  };
  [[nodiscard]] Phase phase() const;
  /// Time since the phase start, reduced to [0, period_ns).
  [[nodiscard]] std::int64_t offsetNs(std::int64_t now_ns, std::int64_t period_ns) const;

  std::int64_t slow_period_ns_;
  std::int64_t fast_period_ns_;
  LedMode mode_ = LedMode::kOff;
  std::int64_t start_ns_ = 0;
};

}  // namespace divsnav::hw
