#include "divsnav/common/clock.h"

#include <ctime>

#include "divsnav/core/units.h"

namespace divsnav::common {
namespace {

std::int64_t nowNs(clockid_t clock) noexcept {
  timespec ts{};
  // Cannot fail for these clocks on Linux (EINVAL/EFAULT only), so the result is not checked.
  ::clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * core::kNsPerS + ts.tv_nsec;
}

}  // namespace

std::int64_t monotonicNowNs() noexcept {
  return nowNs(CLOCK_MONOTONIC);
}

std::int64_t realtimeNowNs() noexcept {
  return nowNs(CLOCK_REALTIME);
}

}  // namespace divsnav::common
