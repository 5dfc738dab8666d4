#include "divsnav/hardware/led_pattern.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace divsnav::hw {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

[[nodiscard]] std::int64_t periodNs(double hz, double fallback_hz) {
  if (std::isnan(hz)) {
    hz = fallback_hz;
  }
  hz = std::clamp(hz, LedPattern::kMinRateHz, LedPattern::kMaxRateHz);
  return std::max<std::int64_t>(std::llround(static_cast<double>(kNsPerS) / hz), 2);
}

}  // namespace

LedPattern::LedPattern(double slow_hz, double fast_hz)
    : slow_period_ns_(periodNs(slow_hz, 1.0)), fast_period_ns_(periodNs(fast_hz, 5.0)) {}

void LedPattern::set(LedMode mode, std::int64_t now_ns) {
  if (mode == mode_) {
    return;
  }
  mode_ = mode;
  start_ns_ = now_ns;
}

LedPattern::Phase LedPattern::phase() const {
  switch (mode_) {
    case LedMode::kOff:
    case LedMode::kOn:
      return {};
    case LedMode::kSlowBlink:
      return {slow_period_ns_, slow_period_ns_ / 2};
    case LedMode::kFastBlink:
      return {fast_period_ns_, fast_period_ns_ / 2};
    case LedMode::kShortFlash:
      return {slow_period_ns_, std::max<std::int64_t>(slow_period_ns_ / kFlashDivisor, 1)};
  }
  return {};
}

std::int64_t LedPattern::offsetNs(std::int64_t now_ns, std::int64_t period_ns) const {
  // Unsigned difference: defined for any two times (monotonic times are far from overflow).
  const auto elapsed = static_cast<std::int64_t>(static_cast<std::uint64_t>(now_ns) -
                                                 static_cast<std::uint64_t>(start_ns_));
  const std::int64_t r = elapsed % period_ns;
  return r < 0 ? r + period_ns : r;
}

bool LedPattern::level(std::int64_t now_ns) const {
  if (mode_ == LedMode::kOn) {
    return true;
  }
  const Phase p = phase();
  if (p.period_ns == 0) {
    return false;
  }
  return offsetNs(now_ns, p.period_ns) < p.on_ns;
}

std::int64_t LedPattern::nextChangeNs(std::int64_t now_ns) const {
  constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  const Phase p = phase();
  if (p.period_ns == 0) {
    return kNever;
  }
  const std::int64_t offset = offsetNs(now_ns, p.period_ns);
  const std::int64_t wait_ns = offset < p.on_ns ? p.on_ns - offset : p.period_ns - offset;
  return now_ns > kNever - wait_ns ? kNever : now_ns + wait_ns;
}

}  // namespace divsnav::hw
