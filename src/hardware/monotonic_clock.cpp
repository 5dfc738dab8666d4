#include <cerrno>
#include <ctime>

#include "divsnav/common/clock.h"
#include "divsnav/hardware/clock.h"

namespace divsnav::hw {

std::int64_t MonotonicClock::nowNs() const {
  return common::monotonicNowNs();
}

void MonotonicClock::sleepUntil(std::int64_t deadline_ns) {
  if (deadline_ns <= 0) {
    return;
  }
  const timespec deadline{static_cast<time_t>(deadline_ns / 1'000'000'000),
                          static_cast<long>(deadline_ns % 1'000'000'000)};
  // An absolute deadline: a signal (EINTR) resumes the same wait, not a fresh interval. The
  // only other error, EINVAL, cannot happen with a normalised timespec and CLOCK_MONOTONIC.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) == EINTR) {
  }
}

}  // namespace divsnav::hw
