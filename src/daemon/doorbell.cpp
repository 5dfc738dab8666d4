#include "doorbell.h"

#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <ctime>

#include "divsnav/core/units.h"

namespace divsnav::daemon {

namespace {

timespec toTimespec(std::int64_t ns) {
  if (ns < 0) {
    ns = 0;
  }
  return timespec{static_cast<time_t>(ns / core::kNsPerS), static_cast<long>(ns % core::kNsPerS)};
}

// std::atomic<std::uint32_t> is a plain 32-bit word on Linux (asserted below), which is what
// the futex calls take.
static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

std::uint32_t* word(std::atomic<std::uint32_t>& a) {
  return reinterpret_cast<std::uint32_t*>(
      &a);  // NOLINT(cppcoreguidelines-pro-type-reinterpret-cast)
}

}  // namespace

void Doorbell::ring() {
  count_.fetch_add(1, std::memory_order_seq_cst);
  if (waiters_.load(std::memory_order_seq_cst) == 0) {
    return;  // nobody inside a wait: the next wait sees the new count and does not sleep
  }
  wake_calls_.fetch_add(1, std::memory_order_relaxed);
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): syscall(2); glibc has no futex().
  (void)syscall(SYS_futex, word(count_), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr, 0);
}

bool Doorbell::waitFor(std::uint32_t seen, std::int64_t timeout_ns) {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const std::int64_t now_ns = static_cast<std::int64_t>(now.tv_sec) * core::kNsPerS + now.tv_nsec;
  return waitUntil(seen, now_ns + timeout_ns);
}

bool Doorbell::waitUntil(std::uint32_t seen, std::int64_t deadline_ns) {
  if (count_.load(std::memory_order_acquire) != seen) {
    return true;
  }
  // Counted in before the kernel compares the count (see the class).
  waiters_.fetch_add(1, std::memory_order_seq_cst);
  const bool rung = sleepUntil(seen, deadline_ns);
  waiters_.fetch_sub(1, std::memory_order_release);
  return rung;
}

bool Doorbell::sleepUntil(std::uint32_t seen, std::int64_t deadline_ns) {
  const timespec deadline = toTimespec(deadline_ns);
  for (;;) {
    if (count_.load(std::memory_order_seq_cst) != seen) {
      return true;
    }
    // FUTEX_WAIT_BITSET takes an absolute CLOCK_MONOTONIC deadline (no FUTEX_CLOCK_REALTIME).
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): syscall(2); glibc has no futex().
    const long r = syscall(SYS_futex, word(count_), FUTEX_WAIT_BITSET_PRIVATE, seen, &deadline,
                           nullptr, FUTEX_BITSET_MATCH_ANY);
    if (r == 0) {
      continue;  // woken (or spuriously): the count says which
    }
    if (errno == EAGAIN) {
      return true;  // the count changed before we slept
    }
    if (errno == ETIMEDOUT) {
      return count_.load(std::memory_order_acquire) != seen;
    }
    // EINTR: a signal; sleep on to the same deadline.
  }
}

}  // namespace divsnav::daemon
