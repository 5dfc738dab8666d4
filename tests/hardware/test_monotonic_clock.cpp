// MonotonicClock: now is CLOCK_MONOTONIC, sleepUntil() never returns before its deadline, not
// even when signals interrupt the sleep. No timing assertion beyond "not before".
#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "divsnav/common/clock.h"
#include "divsnav/hardware/clock.h"

namespace {

using divsnav::hw::MonotonicClock;

TEST(MonotonicClock, NowIsTheMonotonicClock) {
  const MonotonicClock clock;
  const std::int64_t a = divsnav::common::monotonicNowNs();
  const std::int64_t b = clock.nowNs();
  const std::int64_t c = divsnav::common::monotonicNowNs();
  EXPECT_LE(a, b);
  EXPECT_LE(b, c);
}

TEST(MonotonicClock, SleepUntilDoesNotReturnBeforeTheDeadline) {
  MonotonicClock clock;
  for (int i = 0; i < 20; ++i) {
    const std::int64_t deadline = clock.nowNs() + 1'000'000 + i * 100'000;
    clock.sleepUntil(deadline);
    EXPECT_GE(clock.nowNs(), deadline) << i;
  }
}

// A simulated clock whose now and deadline mapping a test sets: a deadline's wall time is
// \a wall_offset_ns after it.
class HeldClock final : public divsnav::hw::Clock {
 public:
  std::int64_t now_ns = 0;
  std::int64_t wall_offset_ns = 0;
  [[nodiscard]] std::int64_t nowNs() const override { return now_ns; }
  void sleepUntil(std::int64_t /*deadline_ns*/) override {}
  [[nodiscard]] std::int64_t monotonicDeadlineNs(std::int64_t deadline_ns) const override {
    return deadline_ns + wall_offset_ns;
  }
};

TEST(Clock, AWaitOnAHeldBackClockLooksAgainSoonInsteadOfAtAPastTime) {
  HeldClock clock;
  const std::int64_t mono_ns = divsnav::common::monotonicNowNs();
  // GIVEN a deadline whose wall time is a second in the past while the clock has not reached it
  clock.now_ns = 1'000;
  clock.wall_offset_ns = mono_ns - 1'000'000'000 - 2'000;
  const std::int64_t wake_ns = clock.wakeDeadlineNs(2'000);
  // THEN the wait ends kHeldClockPollNs from now, not at the past wall time (which would spin)
  const std::int64_t after_ns = divsnav::common::monotonicNowNs();
  EXPECT_GE(wake_ns, mono_ns + divsnav::hw::Clock::kHeldClockPollNs);
  EXPECT_LE(wake_ns, after_ns + divsnav::hw::Clock::kHeldClockPollNs);
  // WHEN the clock has reached the deadline THEN its wall time is returned, past or not
  clock.now_ns = 2'000;
  EXPECT_EQ(clock.wakeDeadlineNs(2'000), 2'000 + clock.wall_offset_ns);
  // AND a deadline whose wall time is still ahead is returned as it is
  clock.now_ns = 1'000;
  clock.wall_offset_ns = mono_ns + 1'000'000'000;
  EXPECT_EQ(clock.wakeDeadlineNs(2'000), 2'000 + clock.wall_offset_ns);
}

TEST(MonotonicClock, WakesAtTheDeadlineItself) {
  const MonotonicClock clock;
  const std::int64_t now_ns = clock.nowNs();
  EXPECT_EQ(clock.wakeDeadlineNs(now_ns + 5'000'000), now_ns + 5'000'000);
  EXPECT_EQ(clock.wakeDeadlineNs(now_ns - 5'000'000), now_ns - 5'000'000);  // passed: reached
}

TEST(MonotonicClock, ADeadlineInThePastReturns) {
  MonotonicClock clock;
  clock.sleepUntil(clock.nowNs() - 1'000'000);
  clock.sleepUntil(0);
  SUCCEED();
}

void onSignal(int) {}

TEST(MonotonicClock, SignalsDuringTheSleepDoNotEndItEarly) {
  // GIVEN a signal handler without SA_RESTART (clock_nanosleep then returns EINTR)
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  struct sigaction old {};
  ASSERT_EQ(sigaction(SIGUSR1, &sa, &old), 0);
  // WHEN another thread signals the sleeper again and again during a 200 ms sleep
  MonotonicClock clock;
  const pthread_t sleeper = pthread_self();
  std::atomic<bool> done{false};
  std::atomic<int> sent{0};
  std::thread signaller([&] {
    while (!done.load()) {
      pthread_kill(sleeper, SIGUSR1);
      ++sent;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  const std::int64_t deadline = clock.nowNs() + 200'000'000;
  clock.sleepUntil(deadline);
  const std::int64_t woke = clock.nowNs();
  done.store(true);
  signaller.join();
  sigaction(SIGUSR1, &old, nullptr);
  // THEN it still slept until the deadline
  EXPECT_GE(woke, deadline);
  EXPECT_GT(sent.load(), 1);
}

}  // namespace
